#!/usr/bin/env python3
"""Usage: mutate.py IN OUT KEY. Copies the witness script IN to OUT with the first occurrence of
the JSON number `"KEY": x` replaced by x/2 (x + 1 for x = 0): a witness number edited, for
run_witnesses.cmake's check that the edited script then fails. Exits 2 if KEY has no number."""
import re
import sys

source, target, key = sys.argv[1:4]
text = open(source, encoding="utf-8").read()
match = re.search(r'("%s": )(-?[0-9][-0-9.eE+]*)' % re.escape(key), text)
if match is None:
    sys.exit("mutate.py: no number for key %r in %s" % (key, source))
value = float(match.group(2))
edited = value / 2 if value != 0 else 1.0
text = text[: match.start(2)] + repr(edited) + text[match.end(2):]
open(target, "w", encoding="utf-8").write(text)
print("%s: %s %s -> %r" % (target, key, match.group(2), edited))
