#!/bin/sh
# The test fuzz.packing_reader (tests/CMakeLists.txt): writes a seed corpus
# with the built jamode, then fuzzes the packing reader for SECONDS.
# Exits 0 only if libFuzzer found nothing; a finding leaves its input in
# WORKDIR (crash-*, timeout-*, oom-*, leak-*) and libFuzzer's report above.
#
#   sh tests/fuzz/run_fuzz.sh JAMODE FUZZER WORKDIR SECONDS
#
# The run starts from the seeds alone with a fixed seed (-seed=1), so every
# run tries the same inputs in the same order, as many as SECONDS allow: the
# test does not fail on one machine and pass on the next by chance. For a
# longer search, run the fuzzer by hand on WORKDIR/corpus with another seed.
set -eu
jamode=$1
fuzzer=$2
work=$3
seconds=$4

rm -rf "$work"
mkdir -p "$work/seeds" "$work/corpus"
seeds=$work/seeds

# Each kind of file jamode writes, small: generated packings (several, and
# sheared), a protocol run (run parameters, solver statistics, contacts with
# stretches, a jammed and certified record) and a relaxed file.
"$jamode" generate --N 4 --phi 0.3 --seed 1 --out "$seeds/generate.h5"
"$jamode" generate --N 16 --phi 0.6 --seed 2 --gamma 0.1 --placement rsa --out "$seeds/rsa.h5"
"$jamode" --protocol compress --N 16 --count 2 --integrator fire --quiet --out "$seeds/compress.h5"
"$jamode" relax --input "$seeds/generate.h5" --out "$seeds/relax.h5" --integrator fire

# Truncated copies: inside the superblock, the root group, the metadata
# that follows, and one byte short.
size=$(wc -c < "$seeds/compress.h5")
for n in 8 64 512 4096 $((size / 2)) $((size - 1)); do
  head -c "$n" "$seeds/compress.h5" > "$seeds/compress-$n.h5"
done
# The same file in HDF5's original format (superblock version 0), which the
# reader refuses outright, when h5repack (hdf5-tools) is at hand.
if command -v h5repack > /dev/null; then
  h5repack --low=0 --high=1 "$seeds/compress.h5" "$seeds/compress-original-format.h5"
fi
echo "run_fuzz.sh: $(ls "$seeds" | wc -l) seeds in $seeds"

# -rss_limit_mb and -timeout make memory growth and hangs findings too
# (hostile files once made the reader allocate 16 GB, or wait on a pipe).
TMPDIR=$work
export TMPDIR
exec "$fuzzer" "$work/corpus" "$seeds" -seed=1 -max_total_time="$seconds" -timeout=10 \
  -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$work/" \
  -dict="$(dirname "$0")/packing_reader.dict"
