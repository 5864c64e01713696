#!/usr/bin/env bash
# Writes the figures of docs/filter.md (before/after images, spectra with the
# peaks notch:auto removes, histograms) from the real test images that
# scripts/fetch-test-data.sh unpacks. Nothing of it is committed.
# usage: docs-figures.sh MULTISCOPE_BIN TESTDATA_DIR OUT_DIR
set -euo pipefail
bin=${1:?usage: docs-figures.sh MULTISCOPE_BIN TESTDATA_DIR OUT_DIR}
data=${2:?usage: docs-figures.sh MULTISCOPE_BIN TESTDATA_DIR OUT_DIR}/root
out=${3:?usage: docs-figures.sh MULTISCOPE_BIN TESTDATA_DIR OUT_DIR}
mkdir -p "$out"

# name, image, pipeline
figures=(
  "halftone|$data/usr/share/doc/opencv-doc/opencv4/html/period_input.jpg|notch:auto,width=10"
  "cell|$data/usr/lib/python3/dist-packages/skimage/data/cell.png|notch:auto,threshold=8"
)
for f in "${figures[@]}"; do
  IFS='|' read -r name image pipeline <<<"$f"
  if [[ ! -f $image ]]; then
    echo "docs-figures: $image is absent (make testdata); skipping $name"
    continue
  fi
  notch=${pipeline#notch:}
  "$bin" filter --pipeline "" "$image" "$out/${name}_before.png" >/dev/null
  "$bin" filter --pipeline "$pipeline" "$image" "$out/${name}_after.png" --json >"$out/${name}_filter.json"
  "$bin" spectrum "$out/${name}_before.png" --out "$out/${name}_spectrum_before.png" --notch "$notch" --mark \
    --json >"$out/${name}_peaks.json"
  "$bin" spectrum "$out/${name}_after.png" --out "$out/${name}_spectrum_after.png" --notch "$notch" --mark >/dev/null
  "$bin" histogram "$out/${name}_before.png" --plot "$out/${name}_histogram_before.png" >/dev/null
  "$bin" filter --pipeline levels:auto "$out/${name}_before.png" "$out/${name}_levels.png" >/dev/null
  "$bin" histogram "$out/${name}_levels.png" --plot "$out/${name}_histogram_levels.png" >/dev/null
  echo "docs-figures: $name: $(grep -o '"peaks":\[[^]]*\]' "$out/${name}_peaks.json" | grep -o '"u"' | wc -l) peaks -> $out/${name}_*.png"
done
