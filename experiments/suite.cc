// Placeholder: the suite file reader lands here (experiments/suite.h).
namespace mnemo::experiments {}  // namespace mnemo::experiments
