# Python bindings (pybind11): see python/README or the top of mnemo_module.cc. (Being written.)
