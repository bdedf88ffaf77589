"""Formats Google Benchmark JSON (scripts/bench) as one table: median and cv per benchmark."""
import json
import sys

data = json.load(open(sys.argv[1]))
rows = {}
for b in data["benchmarks"]:
    if b.get("run_type") != "aggregate":
        continue
    name = b["run_name"]
    rows.setdefault(name, {})[b["aggregate_name"]] = b
ctx = data["context"]
print(f"# {ctx.get('host_name', '?')}: {ctx['num_cpus']} CPUs at {ctx['mhz_per_cpu']} MHz, "
      f"Google Benchmark library build: {ctx.get('library_build_type', '?')} (Debian's; ours is release)")
print(f"| {'benchmark':<44} | {'median':>12} | {'cv':>6} |")
print(f"|{'-' * 46}|{'-' * 14}|{'-' * 8}|")
for name, agg in rows.items():
    med = agg["median"]
    unit = med.get("time_unit", "ns")
    # Manual-time benchmarks time themselves (e.g. thread CPU around the part
    # that matters): their figure is the real_time field.
    field = "real_time" if name.endswith("/manual_time") else "cpu_time"
    cv = agg.get("cv", {}).get(field, 0.0)
    label = med.get("label", "")
    counters = " ".join(f"{k}={v:.1f}" for k, v in med.items() if k.endswith("_us"))
    extra = "  " + " ".join(x for x in (label, counters) if x) if label or counters else ""
    print(f"| {name:<44} | {med[field]:>9.1f} {unit:<2} | {100 * cv:>5.1f}% |{extra}")
