"""Print experiments/retrieval_eval.py JSON lines as one compact row each: standard, shift and OOD cells."""
import json
import sys

for line in sys.stdin:
    try:
        d = json.loads(line)
    except json.JSONDecodeError:
        print(line.rstrip())
        continue
    std = " ".join(f"{k[:5]}={v:g}" for k, v in d["std"].items())
    sh = " ".join(f"{a[0]}{g}={v:g}" for a, dd in d["shift"].items() for g, v in dd.items())
    ood = " ".join(f"{k[:5]}={v:g}" for k, v in d["ood"].items())
    print(f"{d['variant'][:40]:40s} std {d['std_mean']:5.2f} [{std}] | shift min {d['shift_min']} [{sh}] | ood [{ood}] "
          f"| f1 {d['cook_f1']}")
