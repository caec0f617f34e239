# The install / find_package consumer test. (Being written.)
