// The `mnemo` Python module: the oracle's ops (docs/oracle.md) as Python functions on numpy arrays.
//
// Each function builds the oracle's request from its arguments (an omitted argument, or None, is
// not sent, so the contract's default applies), calls the op's handler of cli/oracle/ops.h — the
// very code `mnemo oracle` runs — and turns the response object into a dict: numbers are the
// doubles the oracle prints with %.17g (so bit-identical to a parsed answer), vectors 1-D float64
// arrays, matrices 2-D float64 arrays, integer lists int64 arrays, integers int, booleans bool,
// strings str. Errors are the oracle's: bad input (mnemo::InvalidArgument) and results that are
// not finite or not valid (NonFiniteOutput) raise ValueError with the message `mnemo oracle` would
// answer in its "error" field; any other failure raises RuntimeError("internal error: ...").
//
// Inputs (docs/python.md, "Inputs"): numpy arrays of a real dtype (float16/32/64, longdouble
// rounded to double, signed/unsigned integers), nested lists/tuples, Python numbers and objects
// with __array__ (e.g. a CPU torch tensor). Booleans, strings and other non-numbers reach the
// oracle's readers, which reject them with their message; complex arrays are rejected here.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <exception>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cli/oracle/json_io.h"
#include "cli/oracle/ops.h"
#include "cli/oracle/oracle.h"
#include "core/errors.h"
#include "reference/gaussian_prox.h"
#include "reference/gaussian_sample_fusion.h"
#include "reference/gradient_fusion.h"
#include "reference/perturbed_action.h"
#include "reference/retrieval.h"
#include "reference/sinkhorn.h"
#include "reference/state_similarity.h"

namespace py = pybind11;

namespace mnemo::python {
namespace {

using oracle::Json;

// The nesting a request may have below a field (the oracle's whole line may nest 64 levels).
constexpr int kMaxFieldDepth = 62;

// ---------------------------------------------------------------------------------------------
// The functions: one per op of oracle::Ops() except `ops`, with the contract's field names.

struct Field {
  Field(const char* name_, const char* type_, std::string default_, const char* none_means_ = "")
      : name(name_), type(type_), default_repr(std::move(default_)), none_means(none_means_) {}

  const char* name;
  const char* type;  // for the docstring: vector, matrix, number, integer, string
  // The contract's default as Python source ("'mixed'", "0.5"); "" when the field is required,
  // "None" when the default is not a value (zeros, adaptive, required with another field).
  std::string default_repr;
  const char* none_means;  // with "None": what the oracle does when the field is not sent
};

struct Function {
  const char* op;       // the oracle's op name = the Python function's name
  const char* summary;  // one line, as the heading of the op in docs/oracle.md
  std::vector<Field> fields;
};

std::string Repr(double x) {
  return py::repr(py::float_(x)).cast<std::string>();
}
std::string Repr(long long x) {
  return std::to_string(x);
}
std::string Repr(std::string_view s) {
  return "'" + std::string(s) + "'";
}

// The defaults come from the reference Options structs, as in cli/oracle/ops.cc, so the signatures
// shown cannot drift from the oracle's behaviour (which is what runs: defaults are never sent).
std::vector<Function> MakeFunctions() {
  const SimilarityOptions sim;
  const RetrievalOptions ret;
  const GradientFusionOptions fuse;
  const PerturbationSchedule perturb;
  const SinkhornOptions sk;
  const GaussianSampleFusionOptions sample;
  const auto similarity_fields = [&] {
    return std::vector<Field>{
        {"query", "vector", ""},
        {"keys", "matrix", ""},
        {"kernel", "string", Repr(ToString(sim.kernel))},
        {"alpha", "number", Repr(sim.alpha)},
        {"eps", "number", Repr(sim.eps)},
        {"w_query", "matrix", "None", "required with kernel='attention', ignored otherwise"},
        {"w_key", "matrix", "None", "required with kernel='attention', ignored otherwise"},
    };
  };
  const auto sinkhorn_options = [&] {
    return std::vector<Field>{
        {"epsilon", "number", Repr(sk.epsilon)},
        {"max_iter", "integer", Repr(static_cast<long long>(sk.max_iter))},
        {"tol", "number", Repr(sk.tol)},
        {"domain", "string", Repr(ToString(sk.domain))},
    };
  };
  const auto gaussian_pair = std::vector<Field>{
      {"mean_a", "vector", ""},
      {"std_a", "vector", ""},
      {"mean_b", "vector", ""},
      {"std_b", "vector", ""},
  };

  std::vector<Function> functions;
  functions.push_back({"similarity",
                       "kappa(query, keys[i]) for every key (App. F: eq. 19, 59, 60, 61)",
                       similarity_fields()});
  {
    std::vector<Field> fields = similarity_fields();
    fields.insert(fields.begin() + 2, Field{"values", "matrix", ""});
    fields.push_back({"weighting", "string", Repr(ToString(ret.weighting))});
    fields.push_back({"temperature", "number", Repr(ret.temperature)});
    fields.push_back({"k", "integer", Repr(static_cast<long long>(ret.k))});
    fields.push_back({"k_min", "integer", Repr(static_cast<long long>(ret.k_min))});
    fields.push_back({"k_max", "integer", Repr(static_cast<long long>(ret.k_max))});
    functions.push_back(
        {"retrieve", "Neighbours, weights and the aggregate (eq. 14, 20, 21, 58, 60)", fields});
  }
  functions.push_back({"fuse_gradient",
                       "The fused action-gradient of Mnemo-G (eq. 9, 10; App. B/E)",
                       {
                           {"grad", "vector", ""},
                           {"grad_hist", "vector", ""},
                           {"grad_all_prev", "vector", "None", "zeros"},
                           {"form", "string", Repr(ToString(fuse.form))},
                           {"alpha", "number", Repr(fuse.alpha)},
                           {"eps", "number", Repr(fuse.eps)},
                           {"beta", "number", "None", "the adaptive beta of eq. 10"},
                       }});
  functions.push_back({"perturb_action",
                       "The perturbed action of eq. 11",
                       {
                           {"action", "vector", ""},
                           {"direction", "vector", ""},
                           {"t", "number", ""},
                           {"lambda_min", "number", Repr(perturb.lambda_min)},
                           {"lambda_max", "number", Repr(perturb.lambda_max)},
                           {"t_max", "number", Repr(perturb.t_max)},
                           {"eps", "number", Repr(perturb.eps)},
                       }});
  functions.push_back({"gaussian_w2", "W_2^2 between diagonal Gaussians a and b", gaussian_pair});
  functions.push_back({"gaussian_kl", "KL(a || b) between diagonal Gaussians", gaussian_pair});
  functions.push_back({"gaussian_barycenter",
                       "The W_2 barycentre of diagonal Gaussians (Alg. 3 line 18)",
                       {
                           {"means", "matrix", ""},
                           {"stds", "matrix", ""},
                           {"weights", "vector", ""},
                       }});
  functions.push_back({"gaussian_prox",
                       "The Wasserstein-KL prox of Mnemo-pi (eq. 15; App. C)",
                       {
                           {"mean_hist", "vector", ""},
                           {"std_hist", "vector", ""},
                           {"mean_anchor", "vector", ""},
                           {"std_anchor", "vector", ""},
                           {"rho", "number", ""},
                           {"kl", "string", Repr(ToString(ProxKL::kForward))},
                       }});
  {
    std::vector<Field> fields = {{"a", "vector", ""}, {"b", "vector", ""}, {"cost", "matrix", ""}};
    for (Field& f : sinkhorn_options()) fields.push_back(std::move(f));
    functions.push_back(
        {"sinkhorn", "The entropic transport plan by Sinkhorn's iteration (eq. 16)", fields});
  }
  {
    std::vector<Field> fields = {{"p", "vector", ""}, {"p_hist", "vector", ""}};
    for (Field& f : sinkhorn_options()) fields.push_back(std::move(f));
    functions.push_back({"categorical_fuse", "Alg. 3's categorical fusion, lines 21-30", fields});
  }
  {
    std::vector<Field> fields = {
        {"samples_a", "matrix", ""},
        {"samples_b", "matrix", ""},
        {"transport", "string", Repr("as_written")},  // cli/oracle/ops.cc's default
        {"ddof", "integer", Repr(static_cast<long long>(sample.ddof))},
        {"std_floor", "number", Repr(sample.std_floor)},
    };
    for (Field& f : sinkhorn_options()) fields.push_back(std::move(f));
    functions.push_back(
        {"gaussian_sample_fuse", "Alg. 3's Gaussian sample fusion, lines 19-28", fields});
  }
  return functions;
}

// ---------------------------------------------------------------------------------------------
// Python → request JSON.

[[noreturn]] void ThrowValueError(const std::string& message) {
  throw py::value_error(message);
}

Json FromPython(py::handle value, const std::string& field, int depth);

// numpy's module and scalar/array types, looked up once (FromPython runs per list entry).
struct Numpy {
  py::object module;
  py::object ndarray;
  py::object generic;
};
const Numpy& NumpyTypes() {
  static const Numpy* numpy = [] {
    py::module_ m = py::module_::import("numpy");
    return new Numpy{m, m.attr("ndarray"), m.attr("generic")};  // never freed (see PYBIND11_MODULE)
  }();
  return *numpy;
}

// A numpy array (or scalar) of a real dtype: float arrays are read as float64 (exact for float16
// and float32; longdouble rounds), integer and boolean arrays go through tolist() so that their
// entries keep their JSON type (ints stay ints, booleans are rejected by the oracle's readers).
Json FromNumpy(py::handle value, const std::string& field, int depth) {
  py::object array = NumpyTypes().module.attr("asarray")(value);
  const std::string kind = py::str(array.attr("dtype").attr("kind"));
  if (kind == "f") {
    const auto doubles =
        py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
    if (!doubles) ThrowValueError(field + ": cannot be read as float64");
    // Nested arrays over the C-order buffer: one level per dimension.
    const double* data = doubles.data();
    const py::ssize_t ndim = doubles.ndim();
    if (ndim > kMaxFieldDepth - depth)
      ThrowValueError(field + ": nested deeper than " + std::to_string(kMaxFieldDepth) + " levels");
    std::size_t offset = 0;
    const auto build = [&](auto& self, py::ssize_t dim) -> Json {
      if (dim == ndim) return Json(data[offset++]);
      Json out = Json::array();
      for (py::ssize_t i = 0; i < doubles.shape(dim); ++i) out.push_back(self(self, dim + 1));
      return out;
    };
    return build(build, 0);
  }
  if (kind == "b" || kind == "i" || kind == "u" || kind == "U" || kind == "S" || kind == "O")
    return FromPython(array.attr("tolist")(), field, depth);
  ThrowValueError(field + ": must be an array of real numbers (got an array of dtype " +
                  py::str(array.attr("dtype")).cast<std::string>() + ")");
}

Json FromPython(py::handle value, const std::string& field, int depth) {
  if (depth > kMaxFieldDepth)
    ThrowValueError(field + ": nested deeper than " + std::to_string(kMaxFieldDepth) + " levels");
  if (value.is_none()) return nullptr;
  // numpy first: np.float64 is a Python float, but np.int64, np.bool_ and arrays are not builtins.
  const Numpy& numpy = NumpyTypes();
  if (py::isinstance(value, numpy.ndarray) || py::isinstance(value, numpy.generic))
    return FromNumpy(value, field, depth);
  if (PyBool_Check(value.ptr())) return value.cast<bool>();
  if (PyLong_Check(value.ptr())) {
    int overflow = 0;
    const long long i = PyLong_AsLongLongAndOverflow(value.ptr(), &overflow);
    if (overflow == 0) return i;
    if (overflow > 0) {
      const unsigned long long u = PyLong_AsUnsignedLongLong(value.ptr());
      if (!PyErr_Occurred()) return u;
      PyErr_Clear();
    }
    // Beyond 64 bits: a double, as a JSON parser reads such a literal (±inf beyond 1.8e308,
    // which the oracle's readers reject as not finite).
    const double x = PyLong_AsDouble(value.ptr());
    if (PyErr_Occurred()) {
      PyErr_Clear();
      return overflow > 0 ? HUGE_VAL : -HUGE_VAL;
    }
    return x;
  }
  if (PyFloat_Check(value.ptr())) return value.cast<double>();  // NaN/inf: the readers reject it
  if (PyUnicode_Check(value.ptr())) return value.cast<std::string>();
  if (PyList_Check(value.ptr()) || PyTuple_Check(value.ptr())) {
    Json out = Json::array();
    for (py::handle item : value) out.push_back(FromPython(item, field, depth + 1));
    return out;
  }
  if (PyDict_Check(value.ptr())) {  // an object: the readers reject it where a value is expected
    Json out = Json::object();
    for (const auto& [k, v] : value.cast<py::dict>())
      out[py::str(k).cast<std::string>()] = FromPython(v, field, depth + 1);
    return out;
  }
  if (py::hasattr(value, "__array__")) return FromNumpy(value, field, depth);
  ThrowValueError(field + ": must be a number, a string, a list, a dict or an array (got " +
                  py::str(py::type::of(value).attr("__name__")).cast<std::string>() + ")");
}

// ---------------------------------------------------------------------------------------------
// Response JSON → Python.

// The response fields that are matrices or integer lists (every other list is a vector); needed
// for empty lists only, which carry no element type.
bool IsMatrixField(std::string_view key) {
  return key == "plan" || key == "transported";
}
bool IsIntegerListField(std::string_view key) {
  return key == "indices";
}

py::object ToPython(const Json& value, std::string_view key);

// A JSON array of numbers → 1-D array; of rows → 2-D array (rows have one length: ToJson(Matrix)).
py::object ArrayToPython(const Json& value, std::string_view key) {
  const auto n = static_cast<py::ssize_t>(value.size());
  if (n == 0) {
    if (IsMatrixField(key)) return py::array_t<double>(std::vector<py::ssize_t>{0, 0});
    if (IsIntegerListField(key)) return py::array_t<std::int64_t>(0);
    return py::array_t<double>(0);
  }
  if (value[0].is_array()) {
    const auto cols = static_cast<py::ssize_t>(value[0].size());
    py::array_t<double> out({n, cols});
    auto m = out.mutable_unchecked<2>();
    for (py::ssize_t i = 0; i < n; ++i) {
      const Json& row = value[static_cast<std::size_t>(i)];
      if (!row.is_array() || static_cast<py::ssize_t>(row.size()) != cols)
        throw std::runtime_error(std::string(key) + ": ragged rows in the response");
      for (py::ssize_t j = 0; j < cols; ++j)
        m(i, j) = row[static_cast<std::size_t>(j)].get<double>();
    }
    return out;
  }
  bool all_integers = true;
  bool all_numbers = true;
  for (const Json& x : value) {
    all_integers = all_integers && (x.is_number_integer() || x.is_number_unsigned());
    all_numbers = all_numbers && x.is_number();
  }
  if (all_integers) {
    py::array_t<std::int64_t> out(n);
    auto v = out.mutable_unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i)
      v(i) = value[static_cast<std::size_t>(i)].get<std::int64_t>();
    return out;
  }
  if (all_numbers) {
    py::array_t<double> out(n);
    auto v = out.mutable_unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i) v(i) = value[static_cast<std::size_t>(i)].get<double>();
    return out;
  }
  py::list out;  // names and other lists (the `ops` op's, not bound here)
  for (const Json& x : value) out.append(ToPython(x, key));
  return out;
}

py::object ToPython(const Json& value, std::string_view key) {
  switch (value.type()) {
    case Json::value_t::null:
      return py::none();
    case Json::value_t::boolean:
      return py::bool_(value.get<bool>());
    case Json::value_t::number_integer:
      return py::int_(value.get<std::int64_t>());
    case Json::value_t::number_unsigned:
      return py::int_(value.get<std::uint64_t>());
    case Json::value_t::number_float:
      return py::float_(value.get<double>());
    case Json::value_t::string:
      return py::str(value.get_ref<const std::string&>());
    case Json::value_t::array:
      return ArrayToPython(value, key);
    case Json::value_t::object: {
      py::dict out;
      for (const auto& [k, v] : value.items()) out[py::str(k)] = ToPython(v, k);
      return out;
    }
    default:
      throw std::runtime_error(std::string(key) + ": unexpected JSON value in the response");
  }
}

// ---------------------------------------------------------------------------------------------
// The call: request → handler → response, with HandleLine's error mapping (cli/oracle/oracle.cc).

// The default of every argument: "not given". Omitting a required field raises TypeError as for
// any Python function; passing None sends nothing, so a required field's None gets the oracle's
// "<field>: required" (ValueError).
py::object& NotGiven() {
  static py::object* sentinel = new py::object(py::module_::import("builtins").attr("object")());
  return *sentinel;
}

py::dict Call(const oracle::Op& op,
              const Function& function,
              std::span<const py::object> arguments) {
  Json request = Json::object();
  request["op"] = std::string(op.name);
  for (std::size_t i = 0; i < arguments.size(); ++i) {
    const Field& field = function.fields[i];
    if (arguments[i].is(NotGiven())) {
      if (field.default_repr.empty())
        throw py::type_error(std::string(function.op) + "() missing required argument '" +
                             field.name + "'");
      continue;  // not sent: the contract's default
    }
    if (arguments[i].is_none()) continue;  // null: "not given" to the oracle too
    request[field.name] = FromPython(arguments[i], field.name, 1);
  }
  Json response;
  std::string error;
  bool internal = false;
  {
    py::gil_scoped_release release;  // the handler does not touch Python objects
    try {
      response = op.handler(request);
      oracle::Serialize(response);  // the oracle's output check: NonFiniteOutput on NaN or inf
    } catch (const InvalidArgument& e) {
      error = e.what();
    } catch (const oracle::NonFiniteOutput& e) {
      error = e.what();
    } catch (const std::exception& e) {
      error = std::string("internal error: ") + e.what();
      internal = true;
    } catch (...) {
      error = "internal error: unknown exception";
      internal = true;
    }
  }
  if (!error.empty()) {
    if (internal) throw std::runtime_error(error);
    ThrowValueError(error);
  }
  return ToPython(response, "").cast<py::dict>();
}

std::string Docstring(const oracle::Op& op, const Function& function) {
  std::string signature = std::string(function.op) + "(";
  for (std::size_t i = 0; i < function.fields.size(); ++i) {
    const Field& f = function.fields[i];
    if (i > 0) signature += ", ";
    signature += f.name;
    if (!f.default_repr.empty()) signature += "=" + f.default_repr;
  }
  signature += ") -> dict";
  std::string doc = signature + "\n\n" + function.summary + ".\n\nArguments (docs/oracle.md, `" +
                    function.op + "`):\n";
  for (const Field& f : function.fields) {
    doc += "  " + std::string(f.name) + ": " + f.type;
    if (f.default_repr.empty())
      doc += ", required";
    else if (f.default_repr == "None")
      doc += std::string(", default: ") + f.none_means;
    else
      doc += ", default " + f.default_repr;
    doc += "\n";
  }
  doc += "Returns a dict: " + std::string(op.returns) +
         ".\n\nAn omitted argument, or None, is not sent: the oracle's default applies. Bad "
         "input, and a\nresult that is not finite or not valid, raise ValueError with the "
         "oracle's message.";
  return doc;
}

template <std::size_t>
using AsObject = py::object;

template <std::size_t... I>
void Define(py::module_& m,
            const oracle::Op* op,
            const Function* function,
            const char* doc,
            std::index_sequence<I...> /*fields*/) {
  const auto call = [op, function](AsObject<I>... arguments) {
    const std::array<py::object, sizeof...(I)> values{std::move(arguments)...};
    return Call(*op, *function, values);
  };
  m.def(function->op, call, py::arg_v(function->fields[I].name, NotGiven())..., doc);
}

constexpr std::size_t kMaxFields = 16;

template <std::size_t N = 1>
void DefineWithArity(py::module_& m,
                     const oracle::Op* op,
                     const Function* function,
                     const char* doc) {
  if constexpr (N > kMaxFields) {
    throw std::logic_error(std::string(function->op) + ": more fields than kMaxFields");
  } else {
    if (function->fields.size() == N)
      Define(m, op, function, doc, std::make_index_sequence<N>{});
    else
      DefineWithArity<N + 1>(m, op, function, doc);
  }
}

}  // namespace
}  // namespace mnemo::python

PYBIND11_MODULE(mnemo, m) {
  using namespace mnemo;
  // Our docstrings carry the signature with the contract's defaults (pybind's would show the
  // "not given" sentinel and `object` for every argument).
  py::options options;
  options.disable_function_signatures();
  m.doc() =
      "The Mnemo reference operators (the `mnemo oracle` contract, docs/oracle.md) on numpy "
      "arrays.\nOne function per op, arguments named as the request's fields; see "
      "docs/python.md.";
  python::NumpyTypes();  // results are numpy arrays: fail at import if numpy is missing

  // Built once and never freed: the bound functions point into them.
  static const auto* functions = new std::vector<python::Function>(python::MakeFunctions());
  static auto* docs = new std::vector<std::string>();
  docs->reserve(functions->size());
  py::list names;
  py::dict oracle_fields;  // each op's one-line field summary of cli/oracle/ops.cc, for the tests
  for (const python::Function& function : *functions) {
    const oracle::Op* op = oracle::FindOp(function.op);
    if (op == nullptr)
      throw std::logic_error(std::string("mnemo: the oracle has no op ") + function.op);
    docs->push_back(python::Docstring(*op, function));
    python::DefineWithArity(m, op, &function, docs->back().c_str());
    names.append(function.op);
    oracle_fields[function.op] = std::string(op->fields);
  }
  // Every op but `ops` has a function (checked by tests/python/test_mnemo.py against the binary).
  m.attr("OPS") = py::tuple(names);
  m.attr("_ORACLE_FIELDS") = oracle_fields;
  m.attr("__version__") = std::string(oracle::MnemoVersion());
  m.attr("PROTOCOL_VERSION") = std::string(oracle::kProtocolVersion);
}
