#!/usr/bin/env python3
"""bench/curved_check.py: the measurements and the answer check of bench/run-curved.

  curved_check.py case NAME OUT STAMPED_LOG VERIFY_EXIT RUN_EXIT EXPECTED_EXIT > CASE.json
      One product's figures: per stage wall, user, peak memory (OUT/timings.json), the plan share
      plan / (import + contacts + plan), the longest silence on stderr per stage (from the time-stamped
      log of bench/stamp.py; a stage runs from the previous stage's "done" line of the driver to its own),
      status, steps, the normal clusters the plan stage reports, and the check of the derivable answer:
      complete, every part in the plan, every insertion direction along an axis, the replay
      (`asmplan verify`) clean, plan.json readable by Python's json with its default recursion limit;
      EXPECTED_EXIT: `asmplan verify` of the generator's hand-derived plan (0: the derivation holds).
  curved_check.py table LABEL RESULTS_MD HEADER_FILE CASE.json... : writes (or replaces) the section
      LABEL of RESULTS_MD with one table of all cases side by side.
No third-party modules; exit 0 whatever the figures (the table says what is met)."""
import json
import os
import re
import sys

STAGES = ["import", "contacts", "plan", "render", "report"]


def silences(log_path):
    """{stage: (longest gap s, lines)} from the stamped log."""
    rows = []
    with open(log_path, encoding="utf-8", errors="replace") as f:
        for line in f:
            t, _, text = line.rstrip("\n").partition("\t")
            try:
                rows.append((float(t), text))
            except ValueError:
                pass
    out, stage_i, last, start_count = {}, 0, rows[0][0] if rows else 0.0, 0
    gap, n = 0.0, 0
    for t, text in rows[1:]:
        gap = max(gap, t - last)
        n += 1
        last = t
        m = re.match(r"asmplan: \[\d+/\d+\] (\w+): (done|unchanged)", text)
        if m and m.group(1) in STAGES:
            out[m.group(1)] = (round(gap, 2), n)
            gap, n = 0.0, 0
        elif text.startswith("asmplan: report:") and "FAILED at stage" in text:
            st = re.search(r"FAILED at stage (\w+)", text).group(1)
            out.setdefault(st, (round(gap, 2), n))
            gap, n = 0.0, 0
    return out


def check_plan(out_dir):
    res = {"status": "missing", "steps": 0, "checks": []}
    path = os.path.join(out_dir, "plan.json")
    if not os.path.exists(path):
        res["checks"].append("no plan.json")
        return res
    text = open(path, encoding="utf-8").read()
    try:
        json.loads(text)
        res["json_default_depth"] = "ok"
    except RecursionError:
        res["json_default_depth"] = "RecursionError"
    sys.setrecursionlimit(1000000)
    plan = json.loads(text)
    asm = json.load(open(os.path.join(out_dir, "assembly.json"), encoding="utf-8"))
    names = [p["name"] for p in asm["parts"]]
    res["parts"] = len(names)
    res["triangles"] = sum(p.get("triangles", 0) for p in asm["parts"])
    res["status"] = plan.get("status", "?")
    steps = plan.get("steps", [])
    res["steps"] = len(steps)
    res["locked"] = len(plan.get("locked", []))
    res["directions_evaluated"] = plan.get("stats", {}).get("directions_evaluated")
    seen = set()
    off_axis = 0
    multi = 0
    for s in steps:
        seen.update(s.get("moving", []))
        seen.update(s.get("base", []))
        d = s.get("insert_direction", [0, 0, 0])
        if max(abs(x) for x in d) < 1 - 1e-6:
            off_axis += 1
        if len(s.get("moving", [])) > 1:
            multi += 1
    res["off_axis_steps"] = off_axis
    res["multi_part_steps"] = multi
    missing = [n for n in names if n not in seen]
    res["parts_in_no_step"] = len(missing)
    if res["status"] != "complete":
        res["checks"].append("status %s (expected complete)" % res["status"])
    if missing and len(names) > 1:
        res["checks"].append("%d parts in no step (e.g. %s)" % (len(missing), ", ".join(missing[:3])))
    if off_axis:
        res["checks"].append("%d steps off the axes" % off_axis)
    return res


def case(name, out_dir, log, verify_exit, run_exit, expected_exit):
    r = {"case": name, "run_exit": int(run_exit), "expected_replay_exit": int(expected_exit)}
    tpath = os.path.join(out_dir, "timings.json")
    stages = {}
    if os.path.exists(tpath):
        for s in json.load(open(tpath, encoding="utf-8")).get("stages", []):
            stages[s["stage"]] = {"wall": s.get("wall_s"), "user": s.get("user_s"), "exit": s.get("exit"),
                                  "mb": round(s.get("max_rss_kb", 0) / 1024.0, 1)}
    r["stages"] = stages
    w = lambda s: (stages.get(s) or {}).get("wall")
    if all(w(s) is not None for s in ("import", "contacts", "plan")):
        front = w("import") + w("contacts") + w("plan")
        r["front"] = round(front, 2)
        r["plan_share"] = round(w("plan") / front, 3) if front > 0 else None
    r["silence"] = silences(log)
    clusters = None
    with open(log, encoding="utf-8", errors="replace") as f:
        for line in f:
            m = re.search(r"blocking constraints.*? in (\d+) normal clusters", line)
            if m:
                clusters = int(m.group(1))
    r["normal_clusters"] = clusters
    r.update(check_plan(out_dir))
    r["verify_exit"] = int(verify_exit)
    if r["status"] == "complete" and int(verify_exit) != 0:
        r["checks"].append("replay (asmplan verify) exit %s" % verify_exit)
    if r.get("json_default_depth") == "RecursionError":
        r["checks"].append("plan.json too deep for Python's json")
    r["answer"] = "right" if not r["checks"] else "WRONG: " + "; ".join(r["checks"])
    print(json.dumps(r, indent=1))


def fmt(x, f="%.2f"):
    return "" if x is None else f % x


def verdict(x, lim):
    if x is None:
        return "not measured"
    return "met" if x <= lim else "NOT met"


def table(label, results_md, header_file, files):
    cases = [json.load(open(f, encoding="utf-8")) for f in files]
    lines = [open(header_file, encoding="utf-8").read().rstrip("\n"), ""]
    lines.append("| product | parts | triangles | normal clusters | import s | import MB | contacts s | contacts MB | "
                 "plan s | plan MB | plan share | status | steps | answer | derived plan | "
                 "longest silence s (import/contacts/plan/render/report) |")
    lines.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---|---|---|")
    for c in cases:
        st = c["stages"]
        g = lambda s, k: (st.get(s) or {}).get(k)
        skipped = (st.get("render") or {}).get("exit") == 75  # the stub of bench/run-curved
        sil = "/".join("-" if skipped and s in ("render", "report") else
                       (fmt((c["silence"].get(s) or [None])[0], "%.1f") or "-") for s in STAGES)
        ex = c.get("expected_replay_exit", -1)
        derived = "replays clean" if ex == 0 else ("not run" if ex < 0 else "REPLAY FAILS (exit %d)" % ex)
        plan_exit = g("plan", "exit")
        status = c["status"] + ("" if plan_exit in (0, 3, None) else " (plan exit %s)" % plan_exit)
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            c["case"], c.get("parts", ""), c.get("triangles", ""), c.get("normal_clusters") or "",
            fmt(g("import", "wall")), fmt(g("import", "mb"), "%.1f"), fmt(g("contacts", "wall")),
            fmt(g("contacts", "mb"), "%.1f"), fmt(g("plan", "wall")), fmt(g("plan", "mb"), "%.1f"),
            fmt(c.get("plan_share"), "%.3f"), status, c["steps"], c["answer"], derived, sil))
    lines.append("")
    lines.append("| target (issue 11) | product | measured | |")
    lines.append("|---|---|---:|---|")
    for c in cases:
        st = c["stages"]
        p = (st.get("plan") or {})
        skipped = (st.get("render") or {}).get("exit") == 75
        vals = [v[0] for k, v in c["silence"].items() if not (skipped and k in ("render", "report"))]
        worst = max(vals) if vals else None
        if c["case"].startswith("pump"):
            lines.append("| plans (or proves locked) in < 10 s | %s | %s s, %s | %s |" % (
                c["case"], fmt(p.get("wall")), c["status"],
                "met" if p.get("wall") is not None and p["wall"] < 10 and c["status"] in ("complete", "infeasible")
                and p.get("exit") in (0, 3) else "NOT met"))
        else:
            lines.append("| plan <= 1/5 of import + contacts + plan | %s | %s | %s |" % (
                c["case"], fmt(c.get("plan_share"), "%.3f"), verdict(c.get("plan_share"), 0.2)))
            lines.append("| plan peak < 1 GB | %s | %s MB | %s |" % (c["case"], fmt(p.get("mb"), "%.1f"),
                                                                  verdict(p.get("mb"), 1024)))
        lines.append("| complete, right answer | %s | %s | %s |" % (c["case"], c["status"],
                                                                    "met" if c["answer"] == "right" else "NOT met"))
        lines.append("| longest stderr silence <= 2 s | %s | %s s | %s |" % (c["case"], fmt(worst, "%.1f"),
                                                                           verdict(worst, 2.0)))
    body = "\n".join(lines) + "\n"
    begin, end = "<!-- %s:begin -->" % label, "<!-- %s:end -->" % label
    text = open(results_md, encoding="utf-8").read() if os.path.exists(results_md) else ""
    block = begin + "\n" + body + end + "\n"
    if begin in text and end in text:
        a = text.index(begin)
        b = text.index(end) + len(end) + 1
        text = text[:a] + block + text[b:]
    else:
        text = text.rstrip("\n") + "\n\n" + block
    open(results_md, "w", encoding="utf-8").write(text)
    sys.stdout.write(body)


if __name__ == "__main__":
    if sys.argv[1] == "case":
        case(*sys.argv[2:8])
    elif sys.argv[1] == "table":
        table(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5:])
    else:
        sys.exit("usage: see the docstring of bench/curved_check.py")
