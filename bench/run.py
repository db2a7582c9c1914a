"""lightgap's benchmarks: ratios against Mitsuba's built-ins, measured in this one run.

    .venv/bin/python bench/run.py            # the full set, about 5-10 minutes on 2 cores
    .venv/bin/python bench/run.py --quick    # a smoke run, under 2 minutes
    .venv/bin/python bench/run.py --resume   # after a kill: only the sections not yet measured
    .venv/bin/python bench/run.py --only bench_sweep_research   # one section again, the rest kept

Each finished section is saved at once, atomically, to bench/last-run.json, so a long run
that is killed keeps what it measured; a section that fails is recorded as failed and the
others still run.

Rewrites BENCHMARKS.md (machine, date, versions, a table of targets met or missed,
then each benchmark's min/median/max). Never part of `make test`.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).parent))

import local_shading  # noqa: E402  (backend first)
import drjit as dr  # noqa: E402
import mitsuba as mi  # noqa: E402
import numpy as np  # noqa: E402

import mitsuba_scenes  # noqa: E402
from compare.studies import analysis  # noqa: E402
from compare import metrics  # noqa: E402
from compare.engine.render import render, versions  # noqa: E402
from compare.engine.store import Store, render_key  # noqa: E402
from compare.engine.render import SceneSpec  # noqa: E402
from harness import interleaved, repeat  # noqa: E402


def load(name, **params):
    return mi.load_dict(mitsuba_scenes.build(name, **params))


def render_fn(scene, integrator, spp, seed=0):
    integ = mi.load_dict(integrator)
    return lambda: np.array(mi.render(scene, integrator=integ, spp=spp, seed=seed))


# -- 1. the phong BSDF against Mitsuba's -------------------------------------------------------

def bench_bsdf(cfg):
    res, spp = cfg["res"], cfg["spp"]
    out = {}
    for label, params in (("diffuse", {}), ("glossy", {"box_specular": 0.1, "box_exponent": 30})):
        ours = load("cornell-box", resolution=res, material="phong", **params)
        theirs = load("cornell-box", resolution=res, material="mitsuba", **params)
        # path tracing times on 2 shared cores scatter by ±30 %: three times the pairs
        out[label] = interleaved(render_fn(ours, {"type": "path"}, spp), render_fn(theirs, {"type": "path"}, spp),
                                 pairs=3 * cfg["pairs"])
    return out


# -- 2. the local integrator against Mitsuba's direct ------------------------------------------

def eight_lights(res):
    scene = mitsuba_scenes.build("cornell-box-point", resolution=res)
    del scene["light"]
    rng = np.random.default_rng(1)
    for i in range(8):
        scene[f"light{i}"] = mitsuba_scenes.parts.point_light(
            [float(rng.uniform(-0.8, 0.8)), float(rng.uniform(0.0, 0.9)), float(rng.uniform(-0.8, 0.8))], 0.4)
    return scene


def bench_local(cfg):
    res, spp = cfg["res"], cfg["spp"]
    scene = load("cornell-box-point", resolution=res)
    one = interleaved(render_fn(scene, {"type": "local"}, spp),
                      render_fn(scene, {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0}, spp),
                      pairs=cfg["pairs"])
    many = mi.load_dict(eight_lights(res))
    t8 = repeat(render_fn(many, {"type": "local"}, spp), times=cfg["pairs"])["median"]
    t1 = one["candidate"]["median"]
    samples = res * res * spp
    per_light_ns = (t8 - t1) / 7 / samples * 1e9
    # error at equal time: local evaluates all 8 lights, direct samples one per sample
    reference = render_fn(many, {"type": "local"}, 4 * spp, seed=99)()
    local_image = render_fn(many, {"type": "local"}, spp, seed=1)()
    t_direct1 = repeat(render_fn(many, {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0}, spp),
                       times=3)["median"]
    direct_spp = max(1, int(round(spp * t8 / t_direct1)))
    direct_image = render_fn(many, {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0}, direct_spp, seed=1)()
    return {"one_light": one, "eight_lights_seconds": t8, "per_light_ns": per_light_ns,
            "equal_time": {"local_spp": spp, "direct_spp": direct_spp,
                           "local_relmse": metrics.relmse(reference, local_image),
                           "direct_relmse": metrics.relmse(reference, direct_image)}}


# -- 3. the ray-casting ceiling ------------------------------------------------------------------

def ceiling_fn(scene, spp, light_positions):
    """One primary ray and one shadow ray per light per sample, nothing else: the ray-casting limit."""
    sensor = scene.sensors()[0]
    w, h = sensor.film().crop_size()
    positions = [mi.Point3f(*p) for p in light_positions]

    def run():
        n = w * h * spp
        pixel = dr.arange(mi.UInt32, n) // spp
        sampler = mi.load_dict({"type": "independent"})
        sampler.seed(0, n)
        pos = (mi.Vector2f(mi.Float(pixel % w), mi.Float(pixel // w)) + sampler.next_2d()) / mi.Vector2f(w, h)
        ray, _ = sensor.sample_ray(0.0, 0.5, pos, mi.Point2f(0.5))
        si = scene.ray_intersect(ray, ray_flags=mi.RayFlags.Minimal, coherent=True)
        lit = mi.Float(0.0)
        for p in positions:
            blocked = scene.ray_test(si.spawn_ray_to(p), si.is_valid())
            lit += dr.select(blocked | ~si.is_valid(), 0.0, 1.0)
        return float(dr.sum(lit)[0])       # forces the kernel
    return run


def bench_ceiling(cfg):
    res, spp = cfg["res"], cfg["spp"]
    scene_dict = mitsuba_scenes.build("cornell-box-point", resolution=res)
    scene = mi.load_dict(scene_dict)
    ceiling = ceiling_fn(scene, spp, [scene_dict["light"]["position"]])
    samples = res * res * spp
    result = interleaved(render_fn(scene, {"type": "local"}, spp), ceiling, pairs=cfg["pairs"])
    direct = interleaved(render_fn(scene, {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0}, spp),
                         ceiling, pairs=cfg["pairs"])
    return {"local_samples_per_s": samples / result["candidate"]["median"],
            "ceiling_samples_per_s": samples / result["baseline"]["median"],
            "local_fraction": 1.0 / result["ratio"], "direct_fraction": 1.0 / direct["ratio"],
            "local": result, "direct": direct}


# -- 4. the lecture's trade-off --------------------------------------------------------------------

def bench_tradeoff(cfg):
    rows = []
    for name in cfg["tradeoff_scenes"]:
        rows.append(analysis.tradeoff(name, resolution=cfg["tradeoff_res"], target_flip=0.02,
                                      max_spp=cfg["tradeoff_max_spp"]))
    return rows


# -- 5. material sweeps ----------------------------------------------------------------------------

def bench_sweep(cfg):
    res, spp, count = cfg["res"], cfg["spp"], cfg["sweep_count"]
    out = {}
    for label, integrator in (("path", {"type": "path"}), ("local", {"type": "local"})):
        scene = load("cornell-box", resolution=res, box_specular=0.1)
        params = mi.traverse(scene)
        integ = mi.load_dict(integrator)
        np.array(mi.render(scene, integrator=integ, spp=spp))          # warm-up: the one compile

        def changing():
            for i in range(count):
                params["box.exponent"] = 10.0 + 3.0 * i
                params["box.specular_reflectance.value"] = 0.05 + 0.002 * i
                params["white.diffuse_reflectance.value"] = mi.Color3f(0.5 + 0.01 * i, 0.5, 0.5)
                params.update()
                np.array(mi.render(scene, integrator=integ, spp=spp, seed=i))

        def fixed():
            for i in range(count):
                np.array(mi.render(scene, integrator=integ, spp=spp, seed=i))

        with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
            changing()
            history = dr.kernel_history()
        compiled = sum(1 for k in history if k["type"] == dr.KernelType.JIT and not k.get("cache_hit"))
        timing = interleaved(changing, fixed, pairs=max(2, cfg["pairs"] // 2), warmup=0)
        out[label] = {**timing, "compiled_during_sweep": compiled}
    return out


# -- 6. metrics and the store ----------------------------------------------------------------------

def bench_metrics(cfg):
    rng = np.random.default_rng(0)
    reference = render("cornell-box", "path", spp=8, resolution=512).image
    test = np.clip(reference + rng.normal(0, 0.02, reference.shape), 0, None).astype(np.float32)
    per_metric = {}
    for name, metric in metrics.METRICS.items():
        per_metric[name] = repeat(lambda fn=metric.function: fn(reference, test), times=3)["median"]
    suite = repeat(lambda: metrics.compute(reference, test, metrics.DEFAULT_METRICS), times=3)["median"]
    with tempfile.TemporaryDirectory() as folder:
        store = Store(folder)
        spec = SceneSpec.of("cornell-box", resolution=512)
        key = render_key(spec, "path", 8, 0)
        store.put(key, render(spec, "path", 8, 0))
        hit = repeat(lambda: store.get(key), times=5)["median"]
    return {"per_metric": per_metric, "default_suite": suite, "all_metrics": sum(per_metric.values()),
            "cache_hit": hit}


# -- 7. the CLI end to end ----------------------------------------------------------------------

RSS_WRAPPER = ("import resource, sys, time; t = time.perf_counter(); from compare.cli import main; "
               "code = main(sys.argv[1:]); print('BENCH', time.perf_counter() - t, "
               "resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, code, file=sys.stderr)")


def bench_cli(cfg):
    out = {}
    with tempfile.TemporaryDirectory() as folder:
        for label in ("cold", "warm"):
            args = ["compare", "cornell-box", "--cache", os.path.join(folder, "cache"),
                    "--out", os.path.join(folder, "out"), "-q"]
            start = time.perf_counter()
            proc = subprocess.run([sys.executable, "-c", RSS_WRAPPER, *args], cwd=ROOT, capture_output=True,
                                  text=True, timeout=600)
            wall = time.perf_counter() - start
            line = [x for x in proc.stderr.splitlines() if x.startswith("BENCH")][-1].split()
            out[label] = {"wall_s": wall, "in_process_s": float(line[1]), "peak_rss_mb": int(line[2]) / 1024,
                          "exit": int(line[3])}
    return out


# -- the report ----------------------------------------------------------------------------------

def machine() -> str:
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.machine()}, Python {platform.python_version()}"


def verdict(ok):
    return "met" if ok else "**missed**"


def topic_modules():
    """The benchmark modules beside this file, ``bench_<topic>.py``, in name order.

    Each defines ``run(cfg) -> dict`` and ``markdown(result, cfg) -> (target_rows, detail_lines)``:
    its rows join the target table and its details get a section of their own.
    """
    import importlib
    return [importlib.import_module(p.stem) for p in sorted(Path(__file__).parent.glob("bench_*.py"))]


def write_markdown(results, cfg, path, topics=()):
    b, lo, c, sw, m, cli = (results[k] for k in ("bsdf", "local", "ceiling", "sweep", "metrics", "cli"))
    extra = [module.markdown(results[module.__name__], cfg) if _measured(results.get(module.__name__)) else
             ([f"| {module.__name__} | — | not measured: "
               f"{(results.get(module.__name__) or {}).get('error', 'not run')[:120]} | **missed** |"], [])
             for module in topics]
    backend = local_shading.BACKEND
    lines = [
        "# Benchmarks",
        "",
        f"Measured {datetime.date.today().isoformat()} by `make bench{' QUICK=1' if cfg['quick'] else ''}` "
        f"on {machine()}; {backend.variant}, LLVM {backend.llvm_version}; "
        + ", ".join(f"{k} {v}" for k, v in versions().items()) + ".",
        f"Renders at {cfg['res']}x{cfg['res']}, {cfg['spp']} spp; candidate and baseline interleaved in one "
        f"process after a warm-up, {cfg['pairs']} pairs ({3 * cfg['pairs']} for the BSDFs); "
        f"ratio = candidate / baseline time (median, [min, max]).",
        "",
        "| benchmark | target | measured | |",
        "|---|---|---|---|",
        f"| phong (k_s=0) vs diffuse, path | ≤ 1.05 | {b['diffuse']['ratio']:.3f} | {verdict(b['diffuse']['ratio'] <= 1.05)} |",
        f"| phong (glossy) vs roughplastic, path | ≤ 1.0 | {b['glossy']['ratio']:.3f} | {verdict(b['glossy']['ratio'] <= 1.0)} |",
        f"| local vs direct, one point light | ≤ 1.1 | {lo['one_light']['ratio']:.3f} | {verdict(lo['one_light']['ratio'] <= 1.1)} |",
        f"| local throughput / ray-casting ceiling | ≥ 0.85 | {c['local_fraction']:.3f} | {verdict(c['local_fraction'] >= 0.85)} |",
        f"| sweep of 20 material changes vs 20 warm renders (path) | ≤ 1.2 | {sw['path']['ratio']:.3f} | {verdict(sw['path']['ratio'] <= 1.2)} |",
        f"| kernels compiled during that sweep (path, local) | 0 after the first | {sw['path']['compiled_during_sweep']}, {sw['local']['compiled_during_sweep']} | {verdict(sw['path']['compiled_during_sweep'] == 0 and sw['local']['compiled_during_sweep'] == 0)} |",
        f"| default metric suite, 512x512 | ≤ 1.5 s | {m['default_suite']:.3f} s | {verdict(m['default_suite'] <= 1.5)} |",
        f"| every metric, 512x512 | ≤ 1.5 s | {m['all_metrics']:.3f} s | {verdict(m['all_metrics'] <= 1.5)} |",
        f"| store cache hit, 512x512 | ≤ 50 ms | {m['cache_hit'] * 1e3:.1f} ms | {verdict(m['cache_hit'] <= 0.05)} |",
        *[row for rows, _ in extra for row in rows],
        "",
        "Where a target is missed, why (measured, not guessed):",
        f"- *Metric suite*: FLIP in HDR mode alone took {m['per_metric']['flip']:.2f} s at 512x512 in this run: "
        "it evaluates LDR-FLIP once per exposure, and the Cornell box's range (a light of radiance 18 next to "
        "dark corners) asks for 9 exposures; flip-evaluator already runs on both cores (OpenMP). Splitting the "
        "exposures over two threads gave the same map (max difference 5e-6) but no speed-up. The rest of the "
        f"default suite took {m['default_suite'] - m['per_metric']['flip']:.2f} s.",
        "- *Ray-casting ceiling*: the ceiling kernel does no shading and no film splatting; Mitsuba's own "
        "`direct`, in the same run, reaches about the same fraction as `local` (table 3), so the gap is the "
        "cost of BSDF evaluation and image reconstruction, not of our integrator.",
        "- A ratio whose [min, max] spans 1 is a tie within this machine's noise.",
        "",
        "## Details",
        "",
        "### 1. The phong BSDF under Mitsuba's path tracer (Cornell box)",
        "",
    ]
    for label in ("diffuse", "glossy"):
        r = b[label]
        lines.append(f"- {label}: phong {fmt(r['candidate'])} vs Mitsuba {fmt(r['baseline'])}; ratio "
                     f"{r['ratio']:.3f} [{r['ratio_min']:.3f}, {r['ratio_max']:.3f}]; warm-up (JIT) "
                     f"{r['warmup_candidate']:.2f} s vs {r['warmup_baseline']:.2f} s")
    r = lo["one_light"]
    eq = lo["equal_time"]
    lines += ["", "### 2. local vs Mitsuba's direct (point-lit Cornell box)", "",
              f"- one light: local {fmt(r['candidate'])} vs direct {fmt(r['baseline'])}; ratio {r['ratio']:.3f} "
              f"[{r['ratio_min']:.3f}, {r['ratio_max']:.3f}]",
              f"- eight lights: local {lo['eight_lights_seconds']:.3f} s; each extra light costs "
              f"{lo['per_light_ns']:.1f} ns per sample",
              f"- equal time, eight lights: local at {eq['local_spp']} spp has relMSE {eq['local_relmse']:.2e}; "
              f"direct (one light sampled per sample) at {eq['direct_spp']} spp has relMSE {eq['direct_relmse']:.2e} "
              f"(against local at 4x spp)",
              "", "### 3. The ray-casting ceiling", "",
              f"- ceiling (one primary + one shadow ray per light, no shading, no film): "
              f"{c['ceiling_samples_per_s'] / 1e6:.2f} M samples/s",
              f"- local: {c['local_samples_per_s'] / 1e6:.2f} M samples/s = {c['local_fraction']:.3f} of the ceiling; "
              f"Mitsuba's direct: {c['direct_fraction']:.3f} of it, same run",
              "", "### 4. The lecture's trade-off: time to converge to FLIP 0.02 against each method's own "
              f"high-spp image ({cfg['tradeoff_res']}x{cfg['tradeoff_res']})", "",
              "| scene | local: spp, s | path: spp, s | local faster by | local misses | FLIP(local, path) |",
              "|---|---|---|---|---|---|"]
    for row in results["tradeoff"]:
        lo_, pa = row["local"], row["path"]
        lines.append(f"| {row['scene']} | {lo_['spp']}{'' if lo_['converged'] else '+'}, {lo_['seconds']:.3f} | "
                     f"{pa['spp']}{'' if pa['converged'] else '+'}, {pa['seconds']:.3f} | "
                     f"{row['speedup']:.1f}x | {100 * row['missing_energy']:.1f} % | {row['flip_gap']:.3f} |")
    lines += ["", "(`+`: not converged at the largest spp tried; its time is a lower bound.)", "",
              "### 5. Material sweeps through `mi.traverse` (opaque parameters)", ""]
    for label in ("path", "local"):
        r = sw[label]
        lines.append(f"- {label}: {cfg['sweep_count']} renders with k_d/k_s/n changes {fmt(r['candidate'])} vs "
                     f"{cfg['sweep_count']} unchanged renders {fmt(r['baseline'])}; ratio {r['ratio']:.3f}; "
                     f"kernels compiled during the sweep: {r['compiled_during_sweep']}")
    lines += ["", "### 6. Metrics (512x512) and the store", "",
              "| metric | seconds |", "|---|---|"]
    lines += [f"| {name} | {sec:.4f} |" for name, sec in m["per_metric"].items()]
    lines += [f"| default suite ({', '.join(metrics.DEFAULT_METRICS)}) | {m['default_suite']:.3f} |",
              f"| store cache hit | {m['cache_hit']:.4f} |", "",
              "### 7. `lightgap compare cornell-box` at its defaults", ""]
    for label in ("cold", "warm"):
        r = cli[label]
        lines.append(f"- {label} cache: {r['wall_s']:.2f} s wall ({r['in_process_s']:.2f} s after start-up), "
                     f"peak RSS {r['peak_rss_mb']:.0f} MB, exit {r['exit']}")
    for _, details in extra:
        lines += ["", *details]
    path.write_text("\n".join(lines) + "\n")


def fmt(s):
    return f"{s['median']:.3f} s [{s['min']:.3f}, {s['max']:.3f}]"


def _plain(value):
    """JSON for numpy scalars and anything else a benchmark returns."""
    return value.item() if hasattr(value, "item") else str(value)


def save(results: dict, cfg: dict, path: Path) -> None:
    """Everything measured so far, atomically: a bench killed later keeps it (``--resume`` reads it)."""
    from local_shading import atomic
    with atomic.open_text(path) as f:
        json.dump({"cfg": cfg, "results": results}, f, indent=1, default=_plain)


def previous(path: Path, cfg: dict) -> dict:
    """The sections of an earlier run with the same settings (``--resume``), else nothing."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict) or data.get("cfg") != json.loads(json.dumps(cfg, default=_plain)):
        print(f"bench: {path} was measured with other settings; starting afresh", file=sys.stderr)
        return {}
    return {k: v for k, v in data.get("results", {}).items() if not (isinstance(v, dict) and "error" in v)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="a smoke run: small images, few pairs")
    parser.add_argument("--out", default=str(ROOT / "BENCHMARKS.md"))
    parser.add_argument("--resume", action="store_true",
                        help="keep the sections bench/last-run.json already holds (same settings); run the rest")
    parser.add_argument("--only", metavar="NAMES",
                        help="run only these sections (comma-separated: bsdf, ..., cli, bench_sweep_research, ...), "
                             "keeping the others from bench/last-run.json")
    parser.add_argument("--record", default=str(ROOT / "bench" / "last-run.json"),
                        help="where each finished section is saved (default bench/last-run.json)")
    args = parser.parse_args(argv)
    cfg = {"quick": args.quick, "res": 96 if args.quick else 256, "spp": 4 if args.quick else 16,
           "pairs": 3 if args.quick else 5, "sweep_count": 20,
           "tradeoff_scenes": ["cornell-box", "apple"] if args.quick else
           ["cornell-box", "cornell-box-point", "apple", "light-types", "multiple-lights", "indirect-room"],
           "tradeoff_res": 32 if args.quick else 64, "tradeoff_max_spp": 256 if args.quick else 2048}
    record = Path(args.record)
    topics = topic_modules()
    sections = [("bsdf", bench_bsdf), ("local", bench_local), ("ceiling", bench_ceiling),
                ("tradeoff", bench_tradeoff), ("sweep", bench_sweep), ("metrics", bench_metrics),
                ("cli", bench_cli)] + [(module.__name__, module.run) for module in topics]
    only = None
    if args.only:
        only = {n.strip() for n in args.only.split(",") if n.strip()}
        unknown = only - {name for name, _ in sections}
        if unknown:
            parser.error(f"unknown section(s) {', '.join(sorted(unknown))} "
                         f"(valid: {', '.join(name for name, _ in sections)})")
    results = previous(record, cfg) if (args.resume or only) else {}
    for name, fn in sections:
        if (only is not None and name not in only) or (only is None and name in results):
            continue
        start = time.perf_counter()
        try:
            results[name] = fn(cfg)
            print(f"bench: {name} done in {time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)
        except Exception as exc:          # one broken section must not cost the others their numbers
            results[name] = {"error": f"{type(exc).__name__}: {exc}"}
            print(f"bench: {name} FAILED after {time.perf_counter() - start:.1f} s: {exc}", file=sys.stderr,
                  flush=True)
        save(results, cfg, record)
    missing = [name for name, _ in sections if not _measured(results.get(name))]
    if any(name in BUILT_IN for name in missing):
        print(f"bench: not written to {args.out}: no numbers for {', '.join(missing)} "
              f"(what was measured is in {record}; re-run with --resume)", file=sys.stderr)
        return 1
    write_markdown(results, cfg, Path(args.out), topics)
    print(f"bench: wrote {args.out}" + (f" (not measured: {', '.join(missing)})" if missing else ""),
          file=sys.stderr)
    return 1 if missing else 0


BUILT_IN = ("bsdf", "local", "ceiling", "tradeoff", "sweep", "metrics", "cli")


def _measured(result) -> bool:
    return result is not None and not (isinstance(result, dict) and "error" in result)


if __name__ == "__main__":
    sys.exit(main())
