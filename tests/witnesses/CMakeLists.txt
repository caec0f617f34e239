# The audit's portable witnesses, run with Debian's python3. (Being written.)
