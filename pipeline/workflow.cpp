// `asmplan workflow` (see workflow.h): a fixed Snakefile whose rules are the stages, and a config.yaml holding
// the products, their source directories, size figures, stage arguments and the per-stage resources (memory,
// runtime) scaled from the stages' measured figures (docs/workflow.md).
#include "pipeline/workflow.h"
#include "core/error.h"
#include "core/io.h"
#include "pipeline/batch.h"
#include "pipeline/process.h"
#include "pipeline/report.h"
#include "pipeline/run.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <locale>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace asmplan {

namespace {

// The Snakefile: everything product-specific comes from config.yaml.
const char* kSnakefile = R"SNAKE(# The asmplan catalogue workflow, written by `asmplan workflow` (pipeline/workflow.cpp, docs/workflow.md):
# regenerate it rather than edit it; product-specific settings are in config.yaml.
# The rules are the stages of `asmplan run` (import, contacts, plan, render, report) for every product of
# config.yaml, each with its work files as inputs and outputs, then the catalogue summary (summary.csv,
# summary.json: `asmplan summary`, the code of `asmplan batch`).
#   here:      snakemake --cores 2
#   on Slurm:  snakemake --profile profiles/slurm
import math, os, re, shlex, subprocess

workdir: workflow.basedir
configfile: os.path.join(workflow.basedir, "config.yaml")

BIN = config["bin"]
ASMPLAN = config["asmplan"]
PRODUCTS = config["products"]               # key -> name, dir, parts, triangles
STAGE_ARGS = config.get("stage_args") or {}
RESOURCES = config["resources"]
W = "work/{product}/"
# Values from config.yaml go into params through functions: Snakemake reads "{x}" in a plain string as a
# wildcard, never in what a function returns.

wildcard_constraints:
    product="[A-Za-z0-9._+-]+"

localrules: all, summary

# What Snakemake takes for a wildcard ("{name"): a part file whose path holds one cannot be an input.
_WILDCARD = re.compile(r"\{\s*\w")


def part_files(wildcards):
    """Every file of the product directory (through the link sources/<key>), hidden names skipped, as the
    stage cache of `asmplan run` hashes them: a changed, added or removed file reruns import."""
    return product_files(wildcards.product)


def product_files(key):
    root = os.path.join("sources", key)
    found = []
    for d, dirs, files in os.walk(root):
        dirs[:] = sorted(x for x in dirs if not x.startswith("."))
        found += [os.path.join(d, f) for f in sorted(files) if not f.startswith(".")]
    return [f for f in found if not _WILDCARD.search(f)]


def exe(name):
    """A stage executable, as an input too: a rebuilt stage reruns (as `asmplan run`'s cache would)."""
    path = os.path.join(BIN, name)
    return [] if _WILDCARD.search(path) else [path]


def stage_args(stage):
    return " ".join(shlex.quote(a) for a in STAGE_ARGS.get(stage, []))


def glb_outputs(*names):
    """steps.glb and the report's viewer/ folder, unless the render stage runs with --no-glb."""
    return [] if "--no-glb" in STAGE_ARGS.get("render", []) else [W + n for n in names]


def scaled_value(stage, what, key):
    """A stage's mem_mb or runtime (minutes) for product `key`: base + per_part * parts + per_mtriangle *
    triangles / 1e6 (config.yaml's resources)."""
    r, p = RESOURCES[stage][what], PRODUCTS[key]
    v = r["base"] + r["per_part"] * p["parts"] + r["per_mtriangle"] * p["triangles"] / 1e6
    if stage == "plan" and what == "runtime" and plan_time_limit() > 0:
        v = max(v, plan_time_limit() / 60 + 5)   # the planner stops itself first, with a partial plan
    return v


def scaled(stage, what):
    """A job's mem_mb or runtime, times the attempt (a restarted job gets more)."""
    return lambda wildcards, attempt: int(math.ceil(scaled_value(stage, what, wildcards.product) * attempt))


def plan_time_limit():
    """The plan stage's --time-limit in seconds (asmplan-plan's default 600; 0: none)."""
    args = STAGE_ARGS.get("plan", [])
    for k, a in enumerate(args):
        if a.startswith("--time-limit="):
            return float(a.split("=", 1)[1])
        if a == "--time-limit" and k + 1 < len(args):
            return float(args[k + 1])
    return 600.0


def cpus(stage):
    return RESOURCES[stage].get("cpus", 1)


def stage_shell(command, ok="0"):
    """The stage's command, its stderr in the job's log; an exit status outside `ok` fails the job and is
    the log's last line ("asmplan-workflow: exit N"), else that line is "asmplan-workflow: wall T0 T1" (bash's
    EPOCHREALTIME before and after): asmplan summary reads both. It first removes the temporary files a
    killed run of the stage left beside its outputs (the stages write NAME.tmp.PID.N, then rename it)."""
    return ("t0=$EPOCHREALTIME; for o in {output:q}; do rm -rf -- \"$o\".tmp.*; done; "
            "ASMPLAN_PROGRESS=lines " + command + " 2> {log:q} || {{ s=$?; case ' " + ok +
            " ' in *' '$s' '*) ;; *) echo \"asmplan-workflow: exit $s\" >> {log:q}; exit $s;; esac; }}; "
            "echo \"asmplan-workflow: wall $t0 $EPOCHREALTIME\" >> {log:q}")


def summary_args():
    return " ".join("--product " + " ".join(shlex.quote(x) for x in (p["name"], p["dir"], "work/" + k))
                    for k, p in PRODUCTS.items())


rule all:
    input: "summary.csv", "summary.json"

rule import:
    input: part_files, exe("asmplan-import")
    output: W + "assembly.json", W + "meshes.bin"
    log: W + "logs/import.log"
    params: exe=lambda wc: os.path.join(BIN, "asmplan-import"), src=lambda wc: PRODUCTS[wc.product]["dir"], work=W,
            args=lambda wc: stage_args("import")
    resources: mem_mb=scaled("import", "mem_mb"), runtime=scaled("import", "runtime"), cpus=cpus("import")
    shell: stage_shell("{params.exe:q} {params.src:q} -o {params.work:q} {params.args}")

rule contacts:
    input: W + "assembly.json", W + "meshes.bin", exe("asmplan-contacts")
    output: W + "contacts.json"
    log: W + "logs/contacts.log"
    params: exe=lambda wc: os.path.join(BIN, "asmplan-contacts"), work=W, args=lambda wc: stage_args("contacts")
    resources: mem_mb=scaled("contacts", "mem_mb"), runtime=scaled("contacts", "runtime"), cpus=cpus("contacts")
    shell: stage_shell("{params.exe:q} {params.work:q} {params.args}")

rule plan:
    input: W + "assembly.json", W + "meshes.bin", W + "contacts.json", exe("asmplan-plan")
    output: W + "plan.json"
    log: W + "logs/plan.log"
    params: exe=lambda wc: os.path.join(BIN, "asmplan-plan"), work=W, args=lambda wc: stage_args("plan")
    resources: mem_mb=scaled("plan", "mem_mb"), runtime=scaled("plan", "runtime"), cpus=cpus("plan")
    shell: stage_shell("{params.exe:q} {params.work:q} {params.args}", ok="0 3")   # 3: partial or infeasible

rule render:
    input: W + "assembly.json", W + "meshes.bin", W + "plan.json", exe("asmplan-render")
    output: directory(W + "steps"), W + "exploded.png", W + "assembled.png", glb_outputs("steps.glb")
    log: W + "logs/render.log"
    params: exe=lambda wc: os.path.join(BIN, "asmplan-render"), work=W, args=lambda wc: stage_args("render")
    resources: mem_mb=scaled("render", "mem_mb"), runtime=scaled("render", "runtime"), cpus=cpus("render")
    shell: stage_shell("{params.exe:q} {params.work:q} {params.args}")

rule report:
    input: W + "assembly.json", W + "meshes.bin", W + "contacts.json", W + "plan.json", W + "steps",
           W + "exploded.png", W + "assembled.png", glb_outputs("steps.glb"), exe("asmplan"),
           exe("asmplan-plan")   # plan: --blocking
    output: W + "report.json", W + "report.html", [directory(o) for o in glb_outputs("viewer")]
    log: W + "logs/report.log"
    params: exe=lambda wc: ASMPLAN, work=W, args=lambda wc: stage_args("report")   # -X report:--blocking-timeout=S
    resources: mem_mb=scaled("report", "mem_mb"), runtime=scaled("report", "runtime"), cpus=cpus("report")
    shell: stage_shell("{params.exe:q} report {params.work:q} {params.args}", ok="0 3")

# On Slurm the profile sets mode=bundles (docs/workflow.md, "Bundles"): each bundle of config.yaml is one
# job, `asmplan bundle`, which runs `asmplan run` on its products (bundle_cpus at a time) into work/<key>
# and writes work/<key>/run.done for each run that ended by itself. A product's own failure is its result,
# as in asmplan batch; a run killed by a signal fails the job (exit 75), and the job Snakemake resubmits
# resumes from asmplan run's stage cache. Memory: bundle_cpus times the largest stage's; time: the sum of
# the stages' over bundle_cpus.
BUNDLED = config.get("mode", "stages") == "bundles"
BUNDLES = config.get("bundles") or {}
BUNDLE_CPUS = int(config.get("bundle_cpus", 2))
STAGES = ["import", "contacts", "plan", "render", "report"]
if BUNDLED and sorted(k for ks in BUNDLES.values() for k in ks) != sorted(PRODUCTS):
    raise ValueError("config.yaml: mode bundles needs every product in exactly one of bundles: rerun asmplan workflow")


def bundle_resource(keys, what):
    def f(wildcards, attempt):
        if what == "mem_mb":
            v = BUNDLE_CPUS * max(scaled_value(st, what, k) for st in STAGES for k in keys)
        else:
            v = sum(scaled_value(st, what, k) for st in STAGES for k in keys) / BUNDLE_CPUS
        return int(math.ceil(v * attempt))
    return f


def bundle_args(keys):
    """asmplan bundle's arguments: the stage arguments as -X, then --run DIR WORK_DIR per product (through a
    function: a product directory may hold "{x}")."""
    xs = " ".join("-X " + shlex.quote(st + ":" + a) for st in STAGES for a in STAGE_ARGS.get(st, []))
    runs = " ".join("--run " + shlex.quote(PRODUCTS[k]["dir"]) + " " + shlex.quote("work/" + k) for k in keys)
    return lambda wildcards: xs + " " + runs


for _name, _keys in BUNDLES.items() if BUNDLED else []:
    rule:
        name: "bundle_" + _name
        input: [f for k in _keys for f in product_files(k)],
               [e for x in ["import", "contacts", "plan", "render"] for e in exe("asmplan-" + x)], exe("asmplan")
        output: ["work/" + k + "/run.done" for k in _keys]
        log: "logs/bundles/" + _name + ".log"
        params: exe=lambda wc: ASMPLAN, args=bundle_args(_keys)
        threads: BUNDLE_CPUS
        resources: mem_mb=bundle_resource(_keys, "mem_mb"), runtime=bundle_resource(_keys, "runtime"), cpus=BUNDLE_CPUS
        shell: "ASMPLAN_PROGRESS=lines {params.exe:q} bundle -j {threads} {params.args} 2> {log:q}"

rule summary:
    input: ["work/" + k + "/run.done" for k in PRODUCTS] if BUNDLED else expand(W + "report.json", product=list(PRODUCTS))
    output: "summary.csv", "summary.json"
    params: exe=lambda wc: ASMPLAN, products=lambda wc: summary_args()
    # Exit 3 (some partial or infeasible) is a result; with bundles so is a failed product (its status in
    # summary.csv, as asmplan batch's), and the summary's files, checked by Snakemake, are what counts.
    shell: "{params.exe:q} summary -q -o . {params.products} || {{ s=$?; [ $s -eq 3 ] || {{ " +
           ("echo \"asmplan-workflow: a product failed (exit $s): see summary.csv\" >&2; }}; }}" if BUNDLED else
            "exit $s; }}; }}")

onerror:
    # A failed job (with --keep-going, after the others): the summary still lists every product, the
    # failed ones with the stage and the message of their log.
    subprocess.run([ASMPLAN, "summary", "-q", "-o", "."] +
                   sum((["--product", p["name"], p["dir"], "work/" + k] for k, p in PRODUCTS.items()), []))
)SNAKE";

// The Slurm profiles (Snakemake 7 cluster submission); resources come from the rules. Snakemake 7.21 learns
// that a job ended from marker files its job script writes, which a job killed by Slurm (a node failure, a
// time limit) never writes: the status command asks Slurm instead (docs/workflow.md, "On Slurm").
const char* kSlurmCommon = R"(cluster: "sbatch --parsable --job-name=asmplan-{rule} --mem={resources.mem_mb} --time={resources.runtime} --cpus-per-task={resources.cpus} --output=logs/slurm/%x-%j.log"
cluster-status: "profiles/slurm/status"
cluster-cancel: "scancel"
jobs: 100
latency-wait: 60
restart-times: 2
keep-going: true
rerun-incomplete: true
scheduler: greedy
max-jobs-per-second: 10
max-status-checks-per-second: 20
)";

const char* kSlurmProfile = R"(# Snakemake 7 profile: the asmplan workflow on Slurm (docs/workflow.md), from OUT:
#   snakemake --profile profiles/slurm
# Each job is one bundle of config.yaml (mode=bundles): `asmplan bundle`, the `asmplan run` of a few
# products, about bundle_seconds of estimated work (a big product is a job alone); memory and time from
# config.yaml's resources, times the attempt on a restart. profiles/slurm-stages: one job per stage.
# Written by `asmplan workflow`; run on a one-node Slurm 22.05 cluster (scripts/slurm-local) by the tests.
config: "mode=bundles"
)";

const char* kSlurmStagesProfile = R"(# Snakemake 7 profile: the asmplan workflow on Slurm, one job per stage of each product (docs/workflow.md), from OUT:
#   snakemake --profile profiles/slurm-stages
# Each job is one stage of one product, submitted with sbatch; memory and time come from the rules
# (config.yaml's resources, scaled by the product's parts and triangles, times the attempt on a restart).
# Each job pays Slurm's start and a Snakemake (about 1-2 s): profiles/slurm bundles small products instead.
config: "mode=stages"
)";

// The profile's status command: Snakemake runs it with a job id (sbatch --parsable's "ID" or "ID;CLUSTER")
// and expects one line, running, success or failed.
const char* kSlurmStatus = R"STATUS(#!/usr/bin/env bash
# Snakemake's cluster-status command for the asmplan workflow's Slurm profile (written by `asmplan workflow`,
# docs/workflow.md): prints running, success or failed for the Slurm job id given. Asks scontrol (the
# controller knows every job until MinJobAge after its end), then sacct (the accounting database), then
# sacct --completion (a cluster with only the job completion log: slurm-local without accounting). When the
# controller cannot be reached it says running (Snakemake asks again); a job no one knows has failed.
id=${1%%;*}
out=$(scontrol show job -o "$id" 2>&1)
rc=$?
state=$(sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' <<<"$out" | head -1)
if [ -z "$state" ]; then
  if [ $rc -ne 0 ] && ! grep -qi "invalid job id" <<<"$out"; then echo running; exit 0; fi
  state=$(sacct -n -X -P -j "$id" -o State 2>/dev/null | head -1)
  [ -n "$state" ] || state=$(sacct -c -n -P -j "$id" -o State 2>/dev/null | tail -1)
fi
case "${state%% *}" in
  COMPLETED) echo success ;;
  PENDING|RUNNING|CONFIGURING|COMPLETING|SUSPENDED|REQUEUED|REQUEUE_FED|REQUEUE_HOLD|RESIZING|SIGNALING|STAGE_OUT)
    echo running ;;
  *) echo failed ;;   # FAILED, CANCELLED, TIMEOUT, NODE_FAIL, OUT_OF_MEMORY, BOOT_FAIL, DEADLINE, PREEMPTED, unknown
esac
)STATUS";

// Per-stage resources: base + per_part * parts + per_mtriangle * triangles / 1e6 (MB and minutes): memory at
// least 1.4 times the peaks measured on the samples and the bench products, times far above the measured ones
// (Slurm counts whole minutes; the plan's is at least its --time-limit + 5 min): docs/workflow.md, "Figures".
struct Coeffs {
  const char* stage;
  double mem[3], minutes[3];
  int cpus;
};
const Coeffs kResources[] = {
    {"import", {200, 0.2, 200}, {2, 0, 2}, 1},
    {"contacts", {200, 0.2, 150}, {2, 0.01, 10}, 2},
    {"plan", {200, 1, 500}, {5, 0.05, 30}, 1},
    {"render", {400, 0.5, 300}, {2, 0.02, 10}, 2},
    {"report", {400, 0.5, 1500}, {5, 0.05, 40}, 1},   // the DFA questions plan merged copies (issue 25)
};

// A YAML double-quoted scalar: JSON's string syntax is one (PyYAML reads it).
std::string q(const std::string& s) {
  try {
    return json(s).dump();
  } catch (const json::exception&) {
    throw InputError(s + ": not valid UTF-8 (config.yaml cannot hold it): rename it");
  }
}

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Triangles of one part file: exact for binary and ASCII STL and OBJ (an n-gon is n-2), else the file size
// over 50 bytes (a binary STL's) with `estimated` set.
long file_triangles(const fs::path& f, bool* estimated) {
  std::string ext = lower(f.extension().string());
  std::error_code ec;
  auto size = static_cast<long>(fs::file_size(f, ec));
  if (ec) return 0;
  if (ext == ".stl" && size >= 84) {   // binary: the header's count, when the size agrees
    char head[84];
    std::ifstream in(f, std::ios::binary);
    std::uint32_t n = 0;
    if (in.read(head, 84)) std::memcpy(&n, head + 80, 4);
    if (static_cast<unsigned long long>(size) == 84 + 50ull * n) return n;
  }
  if (ext == ".stl" || ext == ".obj") {
    std::string data = read_file(f.string());
    long tris = 0;
    std::istringstream in(data);
    std::string line;
    while (std::getline(in, line)) {
      std::size_t a = line.find_first_not_of(" \t");
      if (a == std::string::npos) continue;
      if (ext == ".stl" && line.compare(a, 5, "facet") == 0) ++tris;
      if (ext == ".obj" && line.compare(a, 2, "f ") == 0) {
        std::istringstream words(line.substr(a + 2));
        long n = 0;
        for (std::string w; words >> w;) ++n;
        tris += std::max(0L, n - 2);
      }
    }
    return tris;
  }
  *estimated = true;
  return size / 50;
}

const std::set<std::string>& mesh_extensions() {
  static const std::set<std::string> e = {".stl", ".obj", ".ply", ".off", ".gltf", ".glb", ".3mf", ".dae", ".fbx",
                                          ".3ds", ".step", ".stp", ".iges", ".igs", ".brep", ".wrl", ".x3d", ".amf"};
  return e;
}

std::string resources_yaml() {
  std::ostringstream o;
  o << "# Per job: mem_mb (MB) and runtime (minutes) = base + per_part * parts + per_mtriangle * triangles / 1e6,\n"
       "# times the attempt (plan: at least its --time-limit + 5 minutes); cpus: the threads the stage uses (for\n"
       "# Slurm). Above the figures measured on the samples and the bench products (docs/workflow.md); edit them\n"
       "# for your machines.\nresources:\n";
  for (const auto& c : kResources) {
    o << "  " << c.stage << ":\n";
    o << "    mem_mb: {base: " << c.mem[0] << ", per_part: " << c.mem[1] << ", per_mtriangle: " << c.mem[2] << "}\n";
    o << "    runtime: {base: " << c.minutes[0] << ", per_part: " << c.minutes[1] << ", per_mtriangle: " << c.minutes[2]
      << "}\n";
    o << "    cpus: " << c.cpus << "\n";
  }
  return o.str();
}

// config.yaml's bundles (workflow_bundles).
std::string bundles_yaml(const std::vector<WorkflowProduct>& products, double seconds) {
  std::ostringstream o;
  o << "# Bundles: the jobs of the Slurm profile (profiles/slurm sets mode=bundles; profiles/slurm-stages runs\n"
       "# one job per stage instead): each runs `asmplan bundle` on its products, bundle_cpus at a time. Made by\n"
       "# asmplan workflow --bundle-seconds " << seconds << " from an estimate of each product's seconds, 2 + 0.1 * parts +\n"
       "# 150 * triangles / 1e6 (docs/workflow.md, \"Bundles\"); edit freely (every product in one bundle).\n"
       "bundle_cpus: 2\nbundles:\n";
  const auto bundles = workflow_bundles(products, seconds);
  char name[32];
  for (std::size_t b = 0; b < bundles.size(); ++b) {
    std::snprintf(name, sizeof name, "b%03zu", b + 1);
    o << "  " << name << ": [";
    for (std::size_t k = 0; k < bundles[b].size(); ++k) o << (k ? ", " : "") << q(bundles[b][k]);
    o << "]\n";
  }
  return o.str();
}

std::string config_yaml(const WorkflowSettings& s, const std::vector<WorkflowProduct>& products, const std::string& bin) {
  std::ostringstream o;
  o << "# The asmplan workflow's products and settings, written by `asmplan workflow` (docs/workflow.md).\n"
       "# products: key (the work directory work/<key> and the Snakemake wildcard) -> name (as in asmplan batch),\n"
       "# dir (the product directory, linked as sources/<key>), parts and triangles (from the files; triangles\n"
       "# estimated from the size for formats other than STL and OBJ).\n";
  o << "asmplan: " << q((fs::path(bin) / "asmplan").string()) << "\n";
  o << "bin: " << q(bin) << "\n";
  o << "products:\n";
  for (const auto& p : products)
    o << "  " << q(p.key) << ": {name: " << q(p.name) << ", dir: " << q(p.dir) << ", parts: " << p.parts
      << ", triangles: " << p.triangles << (p.triangles_estimated ? ", triangles_estimated: true" : "") << "}\n";
  o << "# Extra arguments per stage (asmplan workflow -X STAGE:ARG, --strategy, --time-limit); a change reruns\n"
       "# that stage of every product (Snakemake's params trigger).\nstage_args:\n";
  for (const auto& st : {"import", "contacts", "plan", "render"}) {
    o << "  " << st << ": [";
    auto it = s.stage_args.find(st);
    if (it != s.stage_args.end())
      for (std::size_t k = 0; k < it->second.size(); ++k) o << (k ? ", " : "") << q(it->second[k]);
    o << "]\n";
  }
  o << resources_yaml();
  o << bundles_yaml(products, s.bundle_seconds);
  return o.str();
}

// OUT/sources/<key> -> the product directory (Snakemake cannot take a path with "{name}" as an input; the
// link's name never holds one).
void link_source(const fs::path& out, const WorkflowProduct& p) {
  fs::path link = out / "sources" / p.key;
  std::error_code ec;
  fs::create_directories(link.parent_path(), ec);
  if (fs::is_symlink(link, ec) || fs::exists(link, ec)) fs::remove(link, ec);
  fs::create_directory_symlink(p.dir, link, ec);
  if (ec) throw InputError(link.string() + ": cannot link it to " + p.dir + ": " + ec.message());
}

}  // namespace

std::vector<std::string> workflow_keys(const std::vector<std::string>& names) {
  std::vector<std::string> keys;
  std::set<std::string> used;
  for (const auto& n : names) {
    std::string base = n;
    for (auto& c : base)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '+' || c == '-')) c = '_';
    if (base.empty() || base == "." || base == "..") base = "product";
    std::string k = base;
    for (int i = 2; used.count(k); ++i) k = base + "-" + std::to_string(i);
    used.insert(k);
    keys.push_back(k);
  }
  return keys;
}

std::vector<std::vector<std::string>> workflow_bundles(const std::vector<WorkflowProduct>& products, double seconds) {
  std::vector<std::vector<std::string>> bundles;
  double sum = 0;
  for (const auto& p : products) {
    double est = estimated_seconds(p);
    if (bundles.empty() || sum + est > seconds) {
      bundles.emplace_back();
      sum = 0;
    }
    bundles.back().push_back(p.key);
    sum += est;
  }
  return bundles;
}

double estimated_seconds(const WorkflowProduct& p) {
  return 2 + 0.1 * p.parts + 150.0 * static_cast<double>(p.triangles) / 1e6;
}

WorkflowProduct measure_product(const std::string& dir) {
  WorkflowProduct p;
  p.dir = fs::weakly_canonical(fs::absolute(dir)).string();
  if (!p.dir.empty() && p.dir.size() > 1 && p.dir.back() == '/') p.dir.pop_back();
  std::vector<fs::path> files;
  fs::path manifest = fs::path(p.dir) / "product.json";
  std::error_code ec;
  if (fs::is_regular_file(manifest, ec)) {
    json m = read_json_file(manifest.string());
    if (m.contains("parts") && m["parts"].is_array()) {
      std::set<std::string> seen;
      for (const auto& part : m["parts"]) {
        ++p.parts;
        if (part.is_object() && part.contains("file") && part["file"].is_string() &&
            seen.insert(part["file"].get<std::string>()).second)
          files.push_back(fs::path(p.dir) / part["file"].get<std::string>());
      }
    }
  }
  if (files.empty()) {   // no manifest parts: every supported file directly in the directory
    for (const auto& e : fs::directory_iterator(p.dir, ec))
      if (e.is_regular_file(ec) && e.path().filename().string()[0] != '.' &&
          mesh_extensions().count(lower(e.path().extension().string())))
        files.push_back(e.path());
    std::sort(files.begin(), files.end());
    if (p.parts == 0) p.parts = static_cast<int>(files.size());
  }
  for (const auto& f : files) p.triangles += file_triangles(f, &p.triangles_estimated);
  return p;
}

namespace {

// The last line of a job's log and the lines before it ("asmplan-workflow: exit N" is the wrapper's).
bool stage_failed(const fs::path& log, int* code, std::string* message) {
  std::error_code ec;
  if (!fs::is_regular_file(log, ec)) return false;
  std::vector<std::string> lines;
  std::istringstream in(read_file(log.string()));
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  const std::string tag = "asmplan-workflow: exit ";
  if (lines.empty() || lines.back().rfind(tag, 0) != 0) return false;   // finished, or killed
  *code = std::atoi(lines.back().c_str() + tag.size());
  lines.pop_back();
  std::string first_error;
  for (const auto& l : lines)
    if (lower(l).find("error") != std::string::npos) { first_error = l; break; }
  if (lines.size() > 20) lines.erase(lines.begin(), lines.end() - 20);
  *message = error_summary(lines, first_error);
  return true;
}

// The jobs' own wall time: the "asmplan-workflow: wall T0 T1" lines of the stages' logs.
double logged_seconds(const fs::path& work) {
  double total = 0;
  const std::string tag = "asmplan-workflow: wall ";
  for (const auto& st : stage_names()) {
    fs::path f = work / "logs" / (st + ".log");
    std::error_code ec;
    if (!fs::is_regular_file(f, ec)) continue;
    std::istringstream in(read_file(f.string()));
    for (std::string l; std::getline(in, l);) {
      if (l.rfind(tag, 0) != 0) continue;
      for (auto& c : l) c = c == ',' ? '.' : c;   // EPOCHREALTIME uses the locale's decimal point
      std::istringstream t(l.substr(tag.size()));
      t.imbue(std::locale::classic());
      double t0 = 0, t1 = 0;
      if (t >> t0 >> t1 && t1 >= t0) total = total + (t1 - t0);
    }
  }
  return total;
}

}  // namespace

BatchRow workflow_row(const std::string& product, const std::string& dir, const std::string& work_dir) {
  BatchRow r;
  r.product = product;
  r.dir = dir;
  r.work_dir = work_dir;
  fs::path w(work_dir);
  std::error_code ec;
  r.exit_code = kExitInternal;
  if (fs::is_regular_file(w / kReportJson, ec)) {
    try {
      std::string st = read_json_file((w / kReportJson).string()).value("status", "");
      if (st == "complete") r.exit_code = kExitOk;
      if (st == "partial" || st == "infeasible") r.exit_code = kExitInfeasible;
    } catch (const std::exception& e) {
      r.message = e.what();
    }
  } else if (!fs::exists(w / "logs", ec) && !fs::exists(w / kAssemblyFile, ec)) {
    // Nothing ran there (a wrong WORK_DIR, or a product not planned yet): bad input, not a crash.
    r.exit_code = kExitInput;
    r.failed_stage = "import";
    r.message = work_dir + ": no stage ran there (no logs/, no " + std::string(kAssemblyFile) + ")";
  } else {
    const std::vector<std::vector<std::string>> outputs = {
        {kAssemblyFile, kMeshStoreFile}, {kContactsFile}, {kPlanFile}, {"exploded.png", "assembled.png"}, {kReportJson}};
    for (std::size_t k = 0; k < stage_names().size() && r.failed_stage.empty(); ++k) {
      const std::string& st = stage_names()[k];
      int code = 0;
      std::string msg;
      if (stage_failed(w / "logs" / (st + ".log"), &code, &msg)) {
        r.failed_stage = st;
        r.exit_code = code == 0 ? kExitInternal : code;
        r.message = "stage " + st + " failed with exit status " + std::to_string(code) + (msg.empty() ? "" : ": " + msg);
      }
      for (const auto& o : outputs[k])
        if (r.failed_stage.empty() && !fs::is_regular_file(w / o, ec)) {
          r.failed_stage = st;
          r.message = "stage " + st + " did not finish (" + o + " is missing; see " + (w / "logs" / (st + ".log")).string() + ")";
        }
    }
  }
  bool timed = false;
  try {
    if (fs::is_regular_file(w / "timings.json", ec)) {   // an asmplan run directory (asmplan bundle's)
      json t = read_json_file((w / "timings.json").string());
      r.wall_s = t.value("wall_s", 0.0);
      timed = true;
      if (r.exit_code == kExitInternal && t.contains("exit") && t["exit"].is_number_integer() &&
          t["exit"].get<int>() != kExitOk && t["exit"].get<int>() != kExitInfeasible)
        r.exit_code = t["exit"].get<int>();   // the run's own exit status, as asmplan batch records it
    }
  } catch (const std::exception&) {
  }
  if (!timed) r.wall_s = logged_seconds(w);
  fill_batch_row(r);
  return r;
}

const std::string& snakefile_text() {
  static const std::string s = kSnakefile;
  return s;
}

std::vector<WorkflowProduct> write_workflow(const WorkflowSettings& s) {
  if (s.product_dirs.empty()) throw InputError("no product directories given");
  fs::path out = fs::absolute(s.out_dir);
  auto names = batch_names(s.product_dirs);
  auto keys = workflow_keys(names);
  std::vector<WorkflowProduct> products;
  for (std::size_t k = 0; k < s.product_dirs.size(); ++k) {
    check_run_dirs(s.product_dirs[k], (out / "work" / keys[k]).string());
    WorkflowProduct p = measure_product(s.product_dirs[k]);
    p.name = names[k];
    p.key = keys[k];
    q(p.name), q(p.dir);   // both must go into config.yaml
    products.push_back(p);
  }
  std::error_code ec;
  fs::create_directories(out / "profiles" / "slurm", ec);
  fs::create_directories(out / "logs" / "slurm", ec);   // sbatch --output needs the directory
  if (ec) throw InputError(out.string() + ": cannot create the output directory: " + ec.message());
  std::string bin = s.bin_dir.empty() ? self_dir() : fs::absolute(s.bin_dir).string();
  for (const auto& p : products) link_source(out, p);
  write_file_atomic((out / "Snakefile").string(), snakefile_text());
  write_file_atomic((out / "config.yaml").string(), config_yaml(s, products, bin));
  write_file_atomic((out / "profiles" / "slurm" / "config.yaml").string(), std::string(kSlurmProfile) + kSlurmCommon);
  fs::create_directories(out / "profiles" / "slurm-stages", ec);
  write_file_atomic((out / "profiles" / "slurm-stages" / "config.yaml").string(),
                    std::string(kSlurmStagesProfile) + kSlurmCommon);
  fs::path status = out / "profiles" / "slurm" / "status";
  write_file_atomic(status.string(), kSlurmStatus);
  fs::permissions(status, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec, fs::perm_options::add, ec);
  if (ec) throw InputError(status.string() + ": cannot make it executable: " + ec.message());
  return products;
}

}  // namespace asmplan
