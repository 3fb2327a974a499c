#include "tools/onnx_export.h"

#include <stdexcept>
#include <utility>
#include <vector>

#include "common/log.h"
#include "common/nn/parameters.h"
#include "common/policy.h"
#include "common/rng.h"
#include "world/world_model.h"

namespace swarm {

namespace {

using Dims = std::vector<int64_t>;

// One Dense layer's parameters: weight out x in, bias out x 1.
struct Layer {
  nn::Matrix weight, bias;
};

// A policy's parameters by part. Feed-forward policies have only `head`, the whole mean
// network; recurrent ones a trunk, the LSTM and a one-layer head.
struct PolicyParts {
  std::vector<Layer> trunk;
  nn::Matrix wx, wh, lstm_bias;  // 4H x in, 4H x H, 4H x 1; gates [i; f; g; o]
  std::vector<Layer> head;
};

// Splits `policy`'s tensors, in GaussianPolicy::Register's order, into their parts with every
// shape checked: a change of that order fails here instead of exporting a wrong graph.
PolicyParts SplitParameters(GaussianPolicy* policy, const Network& net, bool squashed,
                            const std::string& path) {
  nn::ParameterSet set;
  policy->Register(&set);
  const std::vector<nn::Tensor*>& t = set.tensors();
  size_t next = 0;
  auto take = [&](int64_t rows, int64_t cols) -> const nn::Matrix& {
    if (next >= t.size() || t[next]->value.rows() != rows || t[next]->value.cols() != cols)
      throw std::runtime_error(
          fmt::format("{}: parameter {} of the policy is not the {} x {} its network has there",
                      path, next, rows, cols));
    return t[next++]->value;
  };
  auto dense = [&](int64_t in, int64_t out) {
    Layer l;
    l.weight = take(out, in);
    l.bias = take(out, 1);
    return l;
  };
  PolicyParts p;
  const int act = policy->act_size(), out = squashed ? 2 * act : act;
  int64_t in = policy->obs_size();
  std::vector<int64_t> widths(net.hidden().begin(), net.hidden().end());
  if (policy->recurrent()) {
    for (int64_t w : widths) p.trunk.push_back(dense(in, w)), in = w;
    const int64_t h = policy->memory_size();
    p.wx = take(4 * h, in);
    p.wh = take(4 * h, h);
    p.lstm_bias = take(4 * h, 1);
    widths.clear(), in = h;
  }
  for (int64_t w : widths) p.head.push_back(dense(in, w)), in = w;
  p.head.push_back(dense(in, out));
  if (!squashed) take(act, 1);  // log_std: the deterministic action does not use it
  if (next != t.size())
    throw std::runtime_error(
        fmt::format("{}: the policy has {} parameters after its network", path, t.size() - next));
  if (squashed) {  // SAC's head gives [mean; log_std]: only the mean rows are the action's
    Layer& last = p.head.back();
    last.weight = nn::Matrix(last.weight.topRows(act));
    last.bias = nn::Matrix(last.bias.topRows(act));
  }
  return p;
}

// Adds nodes, initializers, inputs and outputs to a graph; each node is named after its
// first output, and every tensor name is used once.
class GraphBuilder {
 public:
  explicit GraphBuilder(onnx::GraphProto* graph) : graph_(graph) {}

  // A float initializer of shape `dims` holding `m` in row-major order (ONNX's), which for
  // an out x in weight is [out, in] and for a column [rows].
  std::string Initializer(const std::string& name, const Dims& dims, const nn::Matrix& m) {
    onnx::TensorProto* t = graph_->add_initializer();
    t->set_name(name);
    t->set_data_type(onnx::TensorProto::FLOAT);
    for (int64_t d : dims) t->add_dims(d);
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      for (Eigen::Index c = 0; c < m.cols(); ++c) t->add_float_data(m(r, c));
    return name;
  }
  std::string Row(const std::string& name, const std::vector<float>& v) {
    return Initializer(
        name, {static_cast<int64_t>(v.size())},
        Eigen::Map<const nn::Matrix>(v.data(), static_cast<Eigen::Index>(v.size()), 1));
  }
  std::string Scalar(const std::string& name, float v) {
    return Initializer(name, {}, nn::Matrix::Constant(1, 1, v));
  }

  onnx::NodeProto* Node(const std::string& op, const std::vector<std::string>& inputs,
                        const std::vector<std::string>& outputs) {
    onnx::NodeProto* n = graph_->add_node();
    n->set_op_type(op);
    n->set_name(outputs.front());
    for (const std::string& i : inputs) n->add_input(i);
    for (const std::string& o : outputs) n->add_output(o);
    return n;
  }
  // x W^T (+ b): Gemm with transB, so that W keeps its out x in layout.
  std::string Gemm(const std::vector<std::string>& inputs, const std::string& out) {
    onnx::AttributeProto* a = Node("Gemm", inputs, {out})->add_attribute();
    a->set_name("transB");
    a->set_type(onnx::AttributeProto::INT);
    a->set_i(1);
    return out;
  }
  // y = W x + b, one row per sample.
  std::string Dense(const std::string& name, const Layer& l, const std::string& x) {
    const std::string w =
        Initializer(name + ".weight", {l.weight.rows(), l.weight.cols()}, l.weight);
    const std::string b = Initializer(name + ".bias", {l.bias.rows()}, l.bias);
    return Gemm({x, w, b}, name);
  }
  std::string Activate(nn::Activation activation, const std::string& x) {
    switch (activation) {
      case nn::Activation::kTanh:
        return Node("Tanh", {x}, {x + ".tanh"})->output(0);
      case nn::Activation::kRelu:
        return Node("Relu", {x}, {x + ".relu"})->output(0);
      case nn::Activation::kIdentity:
        break;
    }
    return x;
  }

  // A graph input or output of batch x width floats.
  void Input(const std::string& name, int64_t width) { Describe(graph_->add_input(), name, width); }
  void Output(const std::string& name, int64_t width) {
    Describe(graph_->add_output(), name, width);
  }

 private:
  static void Describe(onnx::ValueInfoProto* v, const std::string& name, int64_t width) {
    v->set_name(name);
    onnx::TypeProto::Tensor* t = v->mutable_type()->mutable_tensor_type();
    t->set_elem_type(onnx::TensorProto::FLOAT);
    t->mutable_shape()->add_dim()->set_dim_param("batch");
    t->mutable_shape()->add_dim()->set_dim_value(width);
  }

  onnx::GraphProto* graph_;
};

// NormalizeObservation: clamp((obs - mean) * inv_std, +-kObsClip); obs itself without a
// normaliser. Returns the normalised tensor's name.
std::string Normalizer(GraphBuilder* g, const PolicySnapshot& s) {
  if (s.obs_mean.empty()) return kOnnxObs;
  const std::string mean = g->Row("obs_mean", s.obs_mean);
  const std::string inv_std = g->Row("obs_inv_std", s.obs_inv_std);
  g->Node("Sub", {kOnnxObs, mean}, {"obs.centred"});
  g->Node("Mul", {"obs.centred", inv_std}, {"obs.scaled"});
  const std::string lo = g->Scalar("obs_clip_min", -kObsClip);
  const std::string hi = g->Scalar("obs_clip_max", kObsClip);
  return g->Node("Clip", {"obs.scaled", lo, hi}, {"obs.normalized"})->output(0);
}

// Mlp::Infer: every layer but the last activated, the last too when `activate_output`.
std::string Mlp(GraphBuilder* g, const std::string& prefix, const std::vector<Layer>& layers,
                nn::Activation activation, bool activate_output, std::string x) {
  for (size_t l = 0; l < layers.size(); ++l) {
    x = g->Dense(prefix + "." + std::to_string(l), layers[l], x);
    if (l + 1 < layers.size() || activate_output) x = g->Activate(activation, x);
  }
  return x;
}

// Lstm::Step from primitive ops, gates stacked [i; f; g; o]: gates = Wx x + b + Wh h_in,
// c_out = sigmoid(f) c_in + sigmoid(i) tanh(g), h_out = sigmoid(o) tanh(c_out).
std::string LstmStep(GraphBuilder* g, const PolicyParts& p, const std::string& x) {
  const std::string wx = g->Initializer("lstm.wx", {p.wx.rows(), p.wx.cols()}, p.wx);
  const std::string b = g->Initializer("lstm.bias", {p.lstm_bias.rows()}, p.lstm_bias);
  const std::string wh = g->Initializer("lstm.wh", {p.wh.rows(), p.wh.cols()}, p.wh);
  // The bias once, with the input half, as Lstm adds it.
  g->Gemm({x, wx, b}, "lstm.gx");
  g->Gemm({kOnnxHIn, wh}, "lstm.gh");
  g->Node("Add", {"lstm.gx", "lstm.gh"}, {"lstm.gates"});
  onnx::AttributeProto* axis =
      g->Node("Split", {"lstm.gates"}, {"lstm.i", "lstm.f", "lstm.g", "lstm.o"})->add_attribute();
  axis->set_name("axis");
  axis->set_type(onnx::AttributeProto::INT);
  axis->set_i(1);  // no split sizes: four equal parts of 4H
  g->Node("Sigmoid", {"lstm.i"}, {"lstm.i.sigmoid"});
  g->Node("Sigmoid", {"lstm.f"}, {"lstm.f.sigmoid"});
  g->Node("Tanh", {"lstm.g"}, {"lstm.g.tanh"});
  g->Node("Sigmoid", {"lstm.o"}, {"lstm.o.sigmoid"});
  g->Node("Mul", {"lstm.f.sigmoid", kOnnxCIn}, {"lstm.kept"});
  g->Node("Mul", {"lstm.i.sigmoid", "lstm.g.tanh"}, {"lstm.written"});
  g->Node("Add", {"lstm.kept", "lstm.written"}, {kOnnxCOut});
  g->Node("Tanh", {kOnnxCOut}, {"lstm.c.tanh"});
  return g->Node("Mul", {"lstm.o.sigmoid", "lstm.c.tanh"}, {kOnnxHOut})->output(0);
}

void AddMetadata(onnx::ModelProto* m, const std::string& key, const std::string& value) {
  onnx::StringStringEntryProto* e = m->add_metadata_props();
  e->set_key(key);
  e->set_value(value);
}

// The header and metadata_props: what a consumer needs to feed the graph and say where it
// came from (docs/export.md lists the keys).
void DescribeModel(const CheckpointPolicy& cp, int obs_size, int memory, onnx::ModelProto* m) {
  const bool squashed = cp.config.algorithm() == SAC;
  m->set_ir_version(kOnnxIrVersion);
  onnx::OperatorSetIdProto* opset = m->add_opset_import();
  opset->set_domain("");
  opset->set_version(kOnnxOpset);
  m->set_producer_name("swarm_export");
  m->set_producer_version("1");
  m->set_domain("swarm");
  m->set_model_version(cp.snapshot->version);
  m->set_doc_string("The deterministic policy of swarm checkpoint " + cp.path);
  AddMetadata(m, "algorithm", Algorithm_Name(cp.config.algorithm()));
  AddMetadata(m, "action", squashed ? "tanh(mean)" : "mean");
  AddMetadata(m, "obs_size", std::to_string(obs_size));
  AddMetadata(m, "act_size", std::to_string(kActionSize));
  AddMetadata(m, "recurrent", memory > 0 ? "true" : "false");
  if (memory > 0) AddMetadata(m, "memory_size", std::to_string(memory));
  AddMetadata(m, "normalizer",
              cp.snapshot->obs_mean.empty()
                  ? "none"
                  : fmt::format("clip((obs - obs_mean) * obs_inv_std, -{0}, {0})", kObsClip));
  AddMetadata(m, "scenario", cp.scenario.name());
  AddMetadata(m, "observation_layout", ObservationLayoutJson(cp.scenario));
  AddMetadata(m, "checkpoint", cp.path);
  AddMetadata(m, "checkpoint_steps", std::to_string(cp.steps));
  AddMetadata(m, "checkpoint_updates", std::to_string(cp.updates));
  AddMetadata(m, "policy_version", std::to_string(cp.snapshot->version));
}

}  // namespace

std::string ObservationLayoutJson(const Scenario& scenario) {
  const ObservationLayout layout(scenario);
  std::string out = "[";
  for (const ObservationBlockInfo& b : kObservationBlocks) {
    const ObservationBlock& block = layout.*b.block;
    // Names and units are our own constants: nothing in them needs escaping.
    out += fmt::format(
        "{}{{\"name\": \"{}\", \"offset\": {}, \"width\": {}, \"count\": {}, "
        "\"unit\": \"{}\"}}",
        out.size() > 1 ? ", " : "", b.name, block.offset, block.width, b.count(scenario), b.unit);
  }
  return out + "]";
}

onnx::ModelProto ExportOnnx(const CheckpointPolicy& cp) {
  const int obs_size = ObservationLayout(cp.scenario).size;
  const Network& net = cp.config.network();
  const bool squashed = cp.config.algorithm() == SAC;
  Rng rng(0);
  const std::unique_ptr<GaussianPolicy> policy = MakePolicy(cp, obs_size, &rng);
  const PolicyParts parts = SplitParameters(policy.get(), net, squashed, cp.path);
  const int memory = policy->memory_size();

  onnx::ModelProto model;
  DescribeModel(cp, obs_size, memory, &model);
  onnx::GraphProto* graph = model.mutable_graph();
  graph->set_name("swarm_policy");
  GraphBuilder g(graph);
  g.Input(kOnnxObs, obs_size);
  std::string x = Normalizer(&g, *cp.snapshot);
  const nn::Activation activation = ActivationOf(net.activation());
  if (policy->recurrent()) {
    g.Input(kOnnxHIn, memory);
    g.Input(kOnnxCIn, memory);
    x = Mlp(&g, "trunk", parts.trunk, activation, /*activate_output=*/true, x);
    x = LstmStep(&g, parts, x);
  }
  x = Mlp(&g, "mean", parts.head, activation, /*activate_output=*/false, x);
  // The action gets its own name: Identity for PPO's mean, SquashedSample's tanh (zero
  // noise: tanh(mean + exp(log_std) * 0)) for SAC's.
  g.Node(squashed ? "Tanh" : "Identity", {x}, {kOnnxAction});
  g.Output(kOnnxAction, kActionSize);
  if (policy->recurrent()) {
    g.Output(kOnnxHOut, memory);
    g.Output(kOnnxCOut, memory);
  }
  return model;
}

}  // namespace swarm
