#!/usr/bin/env bash
# Check a segflux report in a real browser, offline (issue 15): every <img> of report.html is an
# embedded data: URI that decodes (PNG: signature, IHDR, CRC of every chunk, IDAT inflates to
# height x (1 + width x bytes per pixel); SVG: parses as XML with an <svg> root), nothing is
# fetched from outside (no http:, file: or relative src, no external stylesheet or script),
# headless Chromium loads it (--dump-dom has every figure) and screenshots are written at
# desktop (1280 px) and phone (390 px) widths.
# Usage: check_report.bash REPORT.html SHOTDIR   (exit 0 all passed, 1 a check failed, 77 no chromium)
# Prints one PASS/FAIL line per check. Not a test by itself (tests/browser/mini_report.c and
# tests/demo/demo.sh call it).
set -u
html=$1
shots=$2
mkdir -p "$shots"
chrome=""
for c in chromium chromium-browser google-chrome; do command -v "$c" > /dev/null 2>&1 && { chrome=$c; break; }; done
if [ -z "$chrome" ]; then echo "SKIP: no chromium installed (scripts/install-deps --test installs it)"; exit 77; fi
pass=0
fail=0
check() {
  local name=$1
  shift
  if "$@"; then echo "PASS: $name"; pass=$((pass + 1)); else echo "FAIL: $name"; fail=$((fail + 1)); fi
}
check "every image embedded and decodable, nothing external" python3 - "$html" <<'PY'
import base64, re, struct, sys, zlib
import xml.etree.ElementTree as ET
h = open(sys.argv[1], encoding="utf-8").read()
srcs = re.findall(r'<img\b[^>]*\bsrc="([^"]*)"', h)
figs = len(re.findall(r"<figure\b", h))
ok = True
def bad(msg):
    global ok
    ok = False
    print("  " + msg)
if not srcs: bad("no <img> in the report")
if figs != len(srcs): bad("%d <figure> but %d <img>" % (figs, len(srcs)))
for tag in re.findall(r'<(?:link|script)\b[^>]*(?:href|src)="([^"]*)"', h): bad("external resource " + tag)
for k, s in enumerate(srcs):
    m = re.match(r"data:image/(png|svg\+xml);base64,([A-Za-z0-9+/=]+)$", s)
    if not m:
        bad("image %d is not an embedded PNG/SVG data URI: %.60s" % (k, s)); continue
    data = base64.b64decode(m.group(2), validate=True)
    if m.group(1) == "png":
        if data[:8] != b"\x89PNG\r\n\x1a\n": bad("image %d: no PNG signature" % k); continue
        p, idat, w = 8, b"", 0
        while p < len(data):
            n, = struct.unpack(">I", data[p:p + 4]); t = data[p + 4:p + 8]; body = data[p + 8:p + 8 + n]
            crc, = struct.unpack(">I", data[p + 8 + n:p + 12 + n])
            if zlib.crc32(t + body) & 0xffffffff != crc: bad("image %d: CRC error in %r" % (k, t)); break
            if t == b"IHDR": w, hgt, depth, ctype = struct.unpack(">IIBB", body[:10])
            if t == b"IDAT": idat += body
            p += 12 + n
        if not w: bad("image %d: no IHDR" % k); continue
        bpp = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[ctype] * max(1, depth // 8)
        raw = zlib.decompress(idat)
        if len(raw) != hgt * (1 + (w * bpp if depth >= 8 else (w * depth + 7) // 8)):
            bad("image %d: %d x %d PNG inflates to %d bytes" % (k, w, hgt, len(raw)))
        print("  image %d: PNG %d x %d" % (k, w, hgt))
    else:
        root = ET.fromstring(data)
        if not root.tag.endswith("svg"): bad("image %d: SVG root is %s" % (k, root.tag))
print("  %d images checked" % len(srcs))
sys.exit(0 if ok else 1)
PY
nimg=$(grep -o '<img ' "$html" | wc -l)
# offline: no proxy reachable, every host unresolvable, no background traffic
flags=(--headless --no-sandbox --disable-gpu --disable-background-networking --disable-component-update
       --disable-sync --no-first-run --disable-extensions --proxy-server=127.0.0.1:9
       "--host-resolver-rules=MAP * ~NOTFOUND" --hide-scrollbars)
url="file://$(cd "$(dirname "$html")" && pwd)/$(basename "$html")"
prof=$(mktemp -d)
timeout 120 "$chrome" "${flags[@]}" --user-data-dir="$prof" --dump-dom "$url" > "$shots/dom.html" 2> "$shots/chromium.log"
check "chromium loads the report (dump-dom has all $nimg figures)" \
  bash -c "[ \$(grep -o '<img ' '$shots/dom.html' | wc -l) -eq $nimg ] && [ $nimg -gt 0 ]"
for spec in desktop-top:1280,1000 phone-top:390,844 desktop:1280,5000 phone:390,9000; do
  name=${spec%%:*}
  size=${spec#*:}
  rm -f "$shots/$name.png"
  timeout 120 "$chrome" "${flags[@]}" --user-data-dir="$prof" --window-size="$size" \
    --screenshot="$shots/$name.png" "$url" >> "$shots/chromium.log" 2>&1
  check "screenshot at $name width ($size) written" python3 -c "
import struct, sys
d = open('$shots/$name.png', 'rb').read()
w, h = struct.unpack('>II', d[16:24])
sys.exit(0 if d[:8] == b'\x89PNG\r\n\x1a\n' and w == ${size%%,*} and len(d) > 10000 else 1)"
done
rm -rf "$prof"
echo "check_report: $pass passed, $fail failed (screenshots in $shots)"
[ $fail -eq 0 ]
