#!/bin/bash
# The regression identity check: the 7 interaction scenarios, perfect and noisy, seed 0, no
# solver deadline (results independent of the machine's load), run by the code in SRC.
# usage: regress.sh SRC OUTDIR [--set ...]; then: python regcmp.py OLD_OUT NEW_OUT
# (MUACP: the muacp command to use, default `muacp`; PYTHONPATH=SRC/src picks the code)
SRC=$1; OUT=$2; shift 2
MUACP=${MUACP:-muacp}
for sc in interleave four_lane trucks slow_lv standstill lidar two_way; do
  PYTHONPATH=$SRC/src $MUACP run interaction_$sc --no-figures --no-criticality -q \
    --out $OUT/${sc}_perfect --set solver.deadline=null "$@" >/dev/null 2>&1 || echo "fail $sc"
  PYTHONPATH=$SRC/src $MUACP run interaction_$sc --no-figures --no-criticality -q \
    --out $OUT/${sc}_noisy --set solver.deadline=null --set perception.model=noise \
    --set perception.correlation_time=1.0 --set communication.sigma=0.3 "$@" >/dev/null 2>&1 \
    || echo "fail noisy $sc"
done
