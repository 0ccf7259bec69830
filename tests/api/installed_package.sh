#!/usr/bin/env bash
# Api.InstalledPackageBuildsTheReadmeExample: installs the build tree into a temporary prefix,
# builds README's C++ example (its CMakeLists.txt and main.cpp, taken from README.md) against it
# with find_package(DarkSLAM), and runs it on the first 90 frames of fr1_rpy with the vocabulary
# the install put beside the library (the run is skipped, with a message, without ../shared);
# then imports the installed Python module.
set -euo pipefail
build=$1
src=$2
python=${3:-python3}
tmp=$(mktemp -d /tmp/darkslam-install-XXXXXX)
trap 'rm -rf "$tmp"' EXIT

cmake --install "$build" --prefix "$tmp/prefix" >"$tmp/install.log"
for f in bin/darkslam include/darkslam/darkslam.h lib/cmake/DarkSLAM/DarkSLAMConfig.cmake \
         share/darkslam/vocab/darkslam_k10_L5.dsv share/darkslam/viewer/index.html share/darkslam/viewer/viewer.js; do
  [ -e "$tmp/prefix/$f" ] || { echo "the install lacks $f"; cat "$tmp/install.log"; exit 1; }
done

# The README block after "<!-- example: NAME -->", without its fences.
extract() {
  awk -v tag="<!-- example: $1 -->" '$0 == tag { on = 1; next }
       on && /^```/ { if (inside) exit; inside = 1; next }
       on && inside { print }' "$src/README.md"
}
mkdir -p "$tmp/app"
extract cmake >"$tmp/app/CMakeLists.txt"
extract cpp >"$tmp/app/main.cpp"
[ -s "$tmp/app/CMakeLists.txt" ] && [ -s "$tmp/app/main.cpp" ] || { echo "README.md has no cmake/cpp example"; exit 1; }
echo "main.cpp from README: $(wc -l <"$tmp/app/main.cpp") lines"
cmake -S "$tmp/app" -B "$tmp/app/build" -DCMAKE_PREFIX_PATH="$tmp/prefix" -DCMAKE_BUILD_TYPE=Release >"$tmp/configure.log" \
  || { cat "$tmp/configure.log"; exit 1; }
cmake --build "$tmp/app/build" -j2 >"$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; exit 1; }
lib=$(ldd "$tmp/app/build/my_slam" | awk '/libdarkslam/ { print $3 }')  # awk reads all: no SIGPIPE
case "$lib" in
  "$tmp/prefix/"*) echo "my_slam links $lib" ;;
  *) echo "my_slam should link the installed libdarkslam.so, links '$lib'"; exit 1 ;;
esac

shared=${DARKSLAM_SHARED:-$src/../shared}
if [ -d "$shared/data/tum_fr1_rpy" ]; then
  seq="$tmp/fr1_90"
  mkdir -p "$seq"
  ln -s "$shared/data/tum_fr1_rpy/rgb" "$seq/rgb"
  cp "$shared/data/tum_fr1_rpy/camera.yaml" "$seq/"
  awk '!/^#/ && n++ < 90' "$shared/data/tum_fr1_rpy/rgb.txt" >"$seq/rgb.txt"  # (no pipe: pipefail)
  out=$(cd "$tmp" && env -u DARKSLAM_VOCAB ./app/build/my_slam "$seq/camera.yaml" "$seq" 2>&1) \
    || { echo "$out"; exit 1; }
  tail -n 1 <<<"$out"
  grep -q "vocabulary $tmp/prefix/share/darkslam/vocab/darkslam_k10_L5.dsv" <<<"$out" \
    || { echo "the installed library did not load the installed vocabulary:"; echo "$out"; exit 1; }
  tracked=$(sed -n 's/^tracked \([0-9]*\) of 90 frames.*/\1/p' <<<"$out")
  [ -n "$tracked" ] && [ "$tracked" -ge 36 ] || { echo "expected at least 36 of 90 frames tracked:"; echo "$out"; exit 1; }
else
  echo "../shared not found (set DARKSLAM_SHARED): the example was built but not run"
fi

if [ -d "$tmp/prefix/lib/python3/dist-packages" ]; then
  PYTHONPATH="$tmp/prefix/lib/python3/dist-packages" "$python" -c \
    'import darkslam; print("installed Python module", darkslam.__version__, darkslam.__file__)'
fi
