#!/usr/bin/env bash
# DDS Security identities for a run, made with openssl (./swarm certs; docs/deploy.md,
# "Security"):
#   certs.sh DIR [--protection encrypt|sign] [--domains MIN-MAX]
#       a certificate authority in DIR/ca (its private key never leaves it), the signed
#       governance documents for both protections, and the identities DIR/learner and
#       DIR/actor (all actors share the actor identity)
#   certs.sh DIR --issue learner|actor NAME
#       one more identity, DIR/NAME, signed by DIR's authority: for a new host
# Each identity directory is what one process needs (swarm_learner --security ID_DIR, or
# SWARM_SECURITY=ID_DIR): ca.pem, identity.pem, key.pem, governance.p7s, permissions.p7s.
# The governance requires authentication, protects discovery and liveliness, turns topic
# access control on, and protects payloads: ENCRYPT by default (nobody on the network reads
# weights or scenarios), SIGN with --protection sign (readable on the wire, not alterable;
# about as fast: docs/benchmarks.md, "DDS Security"), both with origin authentication (a
# receiver-specific MAC per message: a reader cannot forge its writer's samples to other
# readers). The learner may write RunSpec and PolicyWeights and read Trajectory and
# ActorStatus; an actor the reverse. --issue takes the protection and domains the authority
# was made with.
set -euo pipefail

die() { echo "swarm certs: $*" >&2; exit 2; }
command -v openssl > /dev/null || die "openssl is not installed (apt-get install openssl)"

dir="" protection="" domains="" issue_role="" issue_name=""
while [ $# -gt 0 ]; do
  case "$1" in
    --protection) [ $# -ge 2 ] || die "--protection needs encrypt or sign"; protection=$2; shift 2 ;;
    --domains) [ $# -ge 2 ] || die "--domains needs MIN-MAX"; domains=$2; shift 2 ;;
    --issue) [ $# -ge 3 ] || die "--issue needs a role (learner or actor) and a name"
      issue_role=$2 issue_name=$3; shift 3 ;;
    -h|--help) sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) [ -z "$dir" ] || die "one directory only (got $dir and $1)"; dir=$1; shift ;;
  esac
done
[ -n "$dir" ] || die "usage: ./swarm certs DIR [--protection encrypt|sign] | DIR --issue ROLE NAME"
ca=$dir/ca
# An authority's settings, from its creation: --issue uses them, and refuses others.
if [ -n "$issue_role" ] && [ -f "$ca/settings" ]; then
  read -r made_protection made_domains < "$ca/settings"
  [ -z "$protection" ] || [ "$protection" = "$made_protection" ] ||
    die "--protection $protection: $ca was made with $made_protection"
  [ -z "$domains" ] || [ "$domains" = "$made_domains" ] ||
    die "--domains $domains: $ca was made with $made_domains"
  protection=$made_protection domains=$made_domains
fi
protection=${protection:-encrypt} domains=${domains:-0-230}
case "$protection" in encrypt|sign) ;;
  *) die "--protection: encrypt or sign (got $protection)" ;; esac
[[ "$domains" =~ ^([0-9]+)-([0-9]+)$ ]] && [ "${BASH_REMATCH[1]}" -le "${BASH_REMATCH[2]}" ] &&
  [ "${BASH_REMATCH[2]}" -le 230 ] || die "--domains: MIN-MAX within 0-230 (got $domains)"
dmin=${BASH_REMATCH[1]} dmax=${BASH_REMATCH[2]}
mkdir -p "$dir"  # with the caller's umask; what is made inside is private first
umask 077

# sign IN OUT: an S/MIME signature by the authority, as DDS Security reads documents.
sign() { openssl smime -sign -in "$1" -text -out "$2" -signer "$ca/ca.pem" -inkey "$ca/ca.key"; }

governance() {  # governance KIND: the document for payload protection KIND
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>$1</discovery_protection_kind>
      <liveliness_protection_kind>$1</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>swarm_*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$1_WITH_ORIGIN_AUTHENTICATION</metadata_protection_kind>
          <data_protection_kind>$1</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
}

topics() { for t in "$@"; do echo "          <topic>$t</topic>"; done; }

permissions() {  # permissions SUBJECT ROLE: what ROLE may publish and subscribe
  local pub sub
  if [ "$2" = learner ]; then
    pub=(swarm_RunSpec swarm_PolicyWeights) sub=(swarm_Trajectory swarm_ActorStatus)
  else
    pub=(swarm_Trajectory swarm_ActorStatus) sub=(swarm_RunSpec swarm_PolicyWeights)
  fi
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$2">
      <subject_name>$1</subject_name>
      <validity><not_before>$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)</not_before><not_after>$(date -u -d '+10 years' +%Y-%m-%dT%H:%M:%S)</not_after></validity>
      <allow_rule>
        <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
        <publish>
          <topics>
$(topics "${pub[@]}")
          </topics>
          <partitions><partition>swarm.*</partition></partitions>
        </publish>
        <subscribe>
          <topics>
$(topics "${sub[@]}")
          </topics>
          <partitions><partition>swarm.*</partition></partitions>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
}

identity() {  # identity ROLE NAME: DIR/NAME for ROLE, subject CN=NAME,O=swarm
  local out=$dir/$2 subject="CN=$2,O=swarm"
  [ ! -e "$out" ] || die "$out exists: remove it first, or issue another name"
  mkdir -p "$out"
  openssl ecparam -name prime256v1 -genkey -noout -out "$out/key.pem" 2> /dev/null
  openssl req -new -key "$out/key.pem" -subj "/O=swarm/CN=$2" -out "$out/identity.csr"
  openssl x509 -req -in "$out/identity.csr" -CA "$ca/ca.pem" -CAkey "$ca/ca.key" \
    -CAcreateserial -days 3650 -sha256 -out "$out/identity.pem" 2> /dev/null
  rm -f "$out/identity.csr"
  cp "$ca/ca.pem" "$out/ca.pem"
  cp "$ca/governance-$protection.p7s" "$out/governance.p7s"
  permissions "$subject" "$1" > "$out/permissions.xml"
  sign "$out/permissions.xml" "$out/permissions.p7s"
  chmod 644 "$out/ca.pem" "$out/identity.pem" "$out"/*.p7s "$out"/*.xml  # key.pem stays 600
  chmod 755 "$out"
  echo "swarm certs: $out ($1, subject $subject, $protection)"
}

if [ -n "$issue_role" ]; then
  [ -f "$ca/ca.key" ] || die "$ca/ca.key not found: make the authority first (./swarm certs $dir)"
  case "$issue_role" in learner|actor) ;; *) die "--issue: learner or actor (got $issue_role)" ;; esac
  [[ "$issue_name" =~ ^[A-Za-z0-9][A-Za-z0-9._-]*$ ]] || die "--issue: a name of letters, digits, . _ - (got '$issue_name')"
  [ "$issue_name" != ca ] || die "--issue: 'ca' is the authority's directory"
  identity "$issue_role" "$issue_name"
  exit 0
fi

[ ! -e "$ca" ] || die "$ca exists: this directory has an authority already (--issue adds identities)"
mkdir -p "$ca"
openssl ecparam -name prime256v1 -genkey -noout -out "$ca/ca.key" 2> /dev/null
openssl req -new -x509 -key "$ca/ca.key" -subj "/O=swarm/CN=swarm CA" -days 3650 -sha256 \
  -out "$ca/ca.pem"
for p in encrypt sign; do
  k=$([ $p = encrypt ] && echo ENCRYPT || echo SIGN)
  governance "$k" > "$ca/governance-$p.xml"
  sign "$ca/governance-$p.xml" "$ca/governance-$p.p7s"
done
echo "$protection $domains" > "$ca/settings"
chmod 644 "$ca/ca.pem" "$ca"/governance-* "$ca/settings"  # ca.key stays 600
chmod 755 "$ca"
identity learner learner
identity actor actor
