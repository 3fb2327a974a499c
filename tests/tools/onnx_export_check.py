#!/usr/bin/python3
"""Checks a swarm_export model against what swarm_sim's policy did (onnx_export_test).

usage: onnx_export_check.py MODEL.onnx POLICY_IO.bin --layout name:width,... --algorithm A

MODEL.onnx must pass onnx.checker.check_model(full_check=True), carry the metadata of
docs/export.md with the given observation layout, and give, evaluated by the small NumPy
interpreter below (ONNX 1.12 has no ReferenceEvaluator and there is no onnxruntime), the
actions that swarm_sim --policy-io recorded to within 1e-5 (max abs difference) for every
observation. Recurrent models are run step by step per agent, from zero state at each
episode's start. Last, one bias is perturbed and the check must then fail: a comparison that
cannot fail proves nothing. Run with Debian's /usr/bin/python3 (python3-onnx, python3-numpy).
"""
import argparse
import json
import sys

try:
    import numpy as np
    import onnx
    from onnx import numpy_helper
except ImportError as e:
    sys.exit(f"onnx_export_check: {e}: needs Debian's python3-onnx and python3-numpy, "
             "run with /usr/bin/python3")

TOLERANCE = 1e-5


def read_policy_io(path):
    """The header and the steps of a swarm_sim --policy-io file (its --help has the layout)."""
    data = open(path, "rb").read()
    if data[:8] != b"swarmpio":
        sys.exit(f"{path}: not a swarm_sim --policy-io file")
    version, obs, act, agents, memory = np.frombuffer(data, "<i4", 5, 8)
    if version != 1:
        sys.exit(f"{path}: version {version}, expected 1")
    step = np.dtype([("episode", "<i4"), ("step", "<i4"), ("obs", "<f4", (agents, obs)),
                     ("action", "<f4", (agents, act))])
    body = data[28:]
    if len(body) % step.itemsize:
        sys.exit(f"{path}: {len(body)} bytes of steps is not a whole number of "
                 f"{step.itemsize}-byte steps")
    return dict(obs=obs, act=act, agents=agents, memory=memory), np.frombuffer(body, step)


def attribute(node, name, default):
    for a in node.attribute:
        if a.name == name:
            return onnx.helper.get_attribute_value(a)
    return default


def gemm(node, a, b, c=None):
    if attribute(node, "transA", 0):
        a = a.T
    if attribute(node, "transB", 0):
        b = b.T
    y = np.float32(attribute(node, "alpha", 1.0)) * (a @ b)
    if c is not None:
        y = y + np.float32(attribute(node, "beta", 1.0)) * c
    return [y]


def split(node, x, sizes=None):
    axis = attribute(node, "axis", 0)
    n = len(node.output)
    if sizes is None:
        if x.shape[axis] % n:
            raise ValueError(f"Split {node.name}: {x.shape[axis]} does not split in {n}")
        sizes = [x.shape[axis] // n] * n
    return np.split(x, np.cumsum(sizes)[:-1], axis=axis)


def sigmoid(x):
    with np.errstate(over="ignore"):  # exp(-x) = inf for very negative x gives 0, as it should
        return 1 / (1 + np.exp(-x))


OPS = {
    "Add": lambda n, a, b: [a + b],
    "Sub": lambda n, a, b: [a - b],
    "Mul": lambda n, a, b: [a * b],
    "Clip": lambda n, x, lo=None, hi=None: [np.clip(x, lo, hi)],
    "Gemm": gemm,
    "Identity": lambda n, x: [x],
    "Relu": lambda n, x: [np.maximum(x, np.float32(0))],
    "Tanh": lambda n, x: [np.tanh(x)],
    "Sigmoid": lambda n, x: [sigmoid(x)],
    "Split": split,
}


def run(model, feeds):
    """Evaluates the graph (nodes in order, as ONNX requires them sorted) in float32."""
    values = {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}
    values.update(feeds)
    for node in model.graph.node:
        if node.op_type not in OPS:
            raise ValueError(f"op {node.op_type} ({node.name}) is not in this interpreter")
        out = OPS[node.op_type](node, *[values[i] if i else None for i in node.input])
        for name, v in zip(node.output, out):
            if v.dtype != np.float32:
                raise ValueError(f"{node.name}: {v.dtype} output")
            values[name] = v
    return [values[o.name] for o in model.graph.output]


def replay(model, header, steps):
    """The model's actions for every recorded step, (steps, agents, act)."""
    if header["memory"] == 0:  # feed-forward: every observation in one batch
        obs = steps["obs"].reshape(-1, header["obs"])
        return run(model, {"obs": obs})[0].reshape(steps["action"].shape)
    actions = np.empty_like(steps["action"])
    zeros = np.zeros((header["agents"], header["memory"]), np.float32)
    h = c = zeros
    for t, s in enumerate(steps):
        if s["step"] == 0:  # an episode starts: swarm_sim's Controller::Begin zeroes the state
            h = c = zeros
        elif s["step"] != steps[t - 1]["step"] + 1:
            sys.exit(f"step {t}: step {s['step']} follows {steps[t - 1]['step']}")
        actions[t], h, c = run(model, {"obs": np.ascontiguousarray(s["obs"]), "h_in": h,
                                       "c_in": c})
    return actions


def check_metadata(model, header, args):
    meta = {p.key: p.value for p in model.metadata_props}
    want = {"obs_size": str(header["obs"]), "act_size": str(header["act"]),
            "algorithm": args.algorithm, "action": "tanh(mean)" if args.algorithm == "SAC"
            else "mean", "recurrent": "true" if header["memory"] else "false"}
    if header["memory"]:
        want["memory_size"] = str(header["memory"])
    for key in ("checkpoint", "checkpoint_steps", "checkpoint_updates", "policy_version",
                "normalizer", "scenario"):
        if key not in meta:
            sys.exit(f"metadata has no {key}: {meta}")
    for key, value in want.items():
        if meta.get(key) != value:
            sys.exit(f"metadata {key} is {meta.get(key)!r}, expected {value!r}")
    layout = json.loads(meta["observation_layout"])
    got = ",".join(f"{b['name']}:{b['width']}" for b in layout)
    if got != args.layout:
        sys.exit(f"metadata observation_layout {got}, expected {args.layout}")
    offset = 0
    for b in layout:
        if b["offset"] != offset:
            sys.exit(f"block {b['name']} at {b['offset']}, expected {offset}")
        offset += b["width"]
    if offset != header["obs"]:
        sys.exit(f"the layout covers {offset} floats, observations have {header['obs']}")
    for io, names in ((model.graph.input, ["obs", "h_in", "c_in"]),
                      (model.graph.output, ["action", "h_out", "c_out"])):
        got = [v.name for v in io]
        if got != names[:1 + 2 * bool(header["memory"])]:
            sys.exit(f"graph inputs/outputs {got}")
        for v in io:
            if v.type.tensor_type.shape.dim[0].dim_param != "batch":
                sys.exit(f"{v.name}: the batch dimension is not symbolic")


def max_diff(model, header, steps):
    return float(np.max(np.abs(replay(model, header, steps) - steps["action"])))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("model")
    p.add_argument("policy_io")
    p.add_argument("--layout", required=True, help="name:width,... of the observation")
    p.add_argument("--algorithm", required=True, help="PPO, TPPO or SAC")
    args = p.parse_args()
    model = onnx.load(args.model)
    onnx.checker.check_model(model, full_check=True)
    header, steps = read_policy_io(args.policy_io)
    check_metadata(model, header, args)
    count = steps["obs"].shape[0] * header["agents"]
    diff = max_diff(model, header, steps)
    kind = f"LSTM {header['memory']}" if header["memory"] else "feed-forward"
    print(f"onnx_export_check: {args.algorithm} {kind}: max abs diff {diff:.3g} over {count} "
          f"observations ({len(steps)} steps x {header['agents']} agents)")
    if not diff <= TOLERANCE:
        sys.exit(f"onnx_export_check: FAIL: max abs diff {diff:.3g} > {TOLERANCE}")
    if count < 1000:
        sys.exit(f"onnx_export_check: FAIL: only {count} observations, need 1000")
    # The same comparison on a wrong model must fail.
    bias = [t for t in model.graph.initializer if t.name.endswith(".bias")][-1]
    wrong = numpy_helper.to_array(bias).copy()
    wrong[0] += 0.1
    bias.CopyFrom(numpy_helper.from_array(wrong, bias.name))
    wrong_diff = max_diff(model, header, steps)
    print(f"onnx_export_check: with {bias.name}[0] + 0.1: max abs diff {wrong_diff:.3g}")
    if not wrong_diff > 100 * TOLERANCE:
        sys.exit("onnx_export_check: FAIL: a perturbed bias went unnoticed")


if __name__ == "__main__":
    main()
