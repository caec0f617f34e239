# Python unittest suites run from ctest. (Being written.)
