# libFuzzer targets and the corpus replay. (Being written.)
