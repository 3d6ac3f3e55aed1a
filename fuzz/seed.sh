#!/usr/bin/env bash
# Builds the fuzzing seed corpora from the shared scenes, the malformed-scene tests and small
# images and meshes Caustica writes itself. Run from the project root: fuzz/seed.sh
set -euo pipefail
cd "$(dirname "$0")/.."
shared=../shared/scenes
mkdir -p fuzz/corpus/{scene_xml,obj,ply,exr,pfm}
for f in $(find "$shared" -name '*.xml' 2>/dev/null) tests/malformed/*.xml assets/*.xml; do
    cp "$f" "fuzz/corpus/scene_xml/$(echo "$f" | md5sum | cut -c1-12).xml"
done
for f in $(find "$shared" -name '*.obj' 2>/dev/null) tests/malformed/data/*.obj; do
    cp "$f" "fuzz/corpus/obj/$(echo "$f" | md5sum | cut -c1-12).obj"
done
cp tests/malformed/data/*.ply fuzz/corpus/ply/
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n' > fuzz/corpus/ply/ascii.ply
cargo run --release -q -- render assets/builtin-cornell.xml -o fuzz/corpus/exr/small.exr --res 8 --spp 1 -q --integrator path
cargo run --release -q -- render assets/builtin-cornell.xml -o fuzz/corpus/exr/aov.exr --res 4 --spp 1 -q --aov direct,photons
cargo run --release -q -- render assets/builtin-cornell.xml -o fuzz/corpus/pfm/small.pfm --res 4 --spp 1 -q --integrator path
