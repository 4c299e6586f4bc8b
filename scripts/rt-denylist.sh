#!/usr/bin/env bash
# Fails if a servo-thread module contains something that allocates, formats, logs or locks
# (docs/runtime.md §2). The list of RT modules is explicit: add a file here when it runs on the
# servo thread. Test modules (after `#[cfg(test)]`) are not scanned.
set -euo pipefail
cd "$(dirname "$0")/.."
pattern='vec!|Vec::new|Box::new|format!|to_string|println!|eprintln!|tracing::|\.lock\('
status=0
for f in $(cat scripts/rt-modules.txt 2>/dev/null | grep -v '^#' || true); do
    [ -f "$f" ] || { echo "rt-denylist: listed file $f does not exist"; status=1; continue; }
    # scan only up to the first #[cfg(test)]
    if awk '/#\[cfg\(test\)\]/{exit} {print FILENAME":"FNR": "$0}' "$f" | grep -E "$pattern" | grep -vE '//.*(rt-ok)'; then
        status=1
    fi
done
if [ $status -ne 0 ]; then echo "rt-denylist: forbidden construct in a servo-thread module (see above)"; fi
exit $status
