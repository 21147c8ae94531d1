"""Reports: statistics, figures, the HTML report and the regression check, on synthetic runs."""

from __future__ import annotations

import csv
import hashlib
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

from harness.logs import LogFormatError, append_jsonl, read_json, write_json_atomic
from reports import check, figures, report, stats
from reports import runs as runs_lib
from reports.runs import Run, final_returns, late_falls, load_runs, return_at_budget

CHROMIUM = pathlib.Path("/usr/bin/chromium")


def make_run(root, name, *, task="cartpole_swingup", variant="d4pg", algo="d4pg", seed=0,
             returns=(100.0, 400.0, 800.0), steps_per_eval=50_000, secs_per_eval=10.0,
             status="finished", device="cpu", algo_config=None, benchmark="quick",
             env_steps_per_s=5000.0, fields=None, meta=None):
  """A run directory whose eval returns are ``returns`` at steps k*steps_per_eval, k>=1;
  ``fields`` are added to (or override) every metrics line, ``meta`` to meta.json."""
  d = pathlib.Path(root) / name
  cfg = {"algo": algo, "variant": variant, "task": task, "backend": "mjx", "seed": seed,
         "benchmark": benchmark,
         "algo_config": algo_config or {"n_step": 5, "prioritized": True,
                                        "critic": "categorical", "num_actors": 4}}
  write_json_atomic(d / "config.json", cfg)
  write_json_atomic(d / "meta.json", {"status": status, "device": device, "backend": "mjx",
                                      "start_time": "2025-01-01T00:00:00", "versions": {},
                                      **(meta or {})})
  (d / "metrics.jsonl").touch()
  for k, ret in enumerate(returns, start=1):
    base = {"actor_steps": k * steps_per_eval, "learner_steps": k * 100,
            "wall_clock_s": k * secs_per_eval, "compile_s": 5.0, "eval_s": k * 1.0,
            "env_steps_per_s": env_steps_per_s, "updates_per_s": 10.0, **(fields or {})}
    append_jsonl(d / "metrics.jsonl", {**base, "train/critic_loss": 1.0})
    append_jsonl(d / "metrics.jsonl", {**base, "eval_return_mean": ret, "eval_return_std": 1.0,
                                       "eval_return_count": 10})
  return d


def tree_digest(root) -> str:
  h = hashlib.sha256()
  for p in sorted(pathlib.Path(root).rglob("*")):
    if p.is_file():
      h.update(str(p.relative_to(root)).encode() + p.read_bytes())
  return h.hexdigest()


# --- stats -----------------------------------------------------------------------------------

def test_bootstrap_ci_matches_normal_theory_for_large_n():
  x = np.random.default_rng(1).normal(3.0, 2.0, size=2000)
  point, lo, hi = stats.bootstrap_ci(x, n_boot=2000, seed=0)
  half = 1.96 * x.std(ddof=1) / np.sqrt(x.size)
  assert point == pytest.approx(x.mean())
  assert lo == pytest.approx(x.mean() - half, abs=0.15 * half)
  assert hi == pytest.approx(x.mean() + half, abs=0.15 * half)


def test_bootstrap_is_seeded_and_one_seed_collapses():
  x = [1.0, 5.0, 2.0, 8.0]
  assert stats.bootstrap_ci(x, seed=3) == stats.bootstrap_ci(x, seed=3)
  assert stats.bootstrap_ci([4.0]) == (4.0, 4.0, 4.0)


def test_iqm_of_known_array():
  assert stats.iqm(np.arange(8.0)) == pytest.approx(np.mean([2, 3, 4, 5]))
  assert stats.iqm([1.0, 2.0, 3.0, 100.0]) == pytest.approx(2.5)  # outlier trimmed


def test_probability_of_improvement_dominated_and_identical():
  x = {"a": np.array([5.0, 6.0, 7.0]), "b": np.array([1.0, 2.0])}
  y = {"a": np.array([1.0, 2.0, 3.0]), "b": np.array([0.0, 0.5])}
  assert stats.probability_of_improvement(x, y, n_boot=200) == (1.0, 1.0, 1.0)
  assert stats.probability_of_improvement(y, x, n_boot=200) == (0.0, 0.0, 0.0)
  assert stats.probability_of_improvement(x, x, n_boot=200)[0] == pytest.approx(0.5)


def test_aggregate_ci_stratified_brackets_point():
  scores = {"a": np.array([0.1, 0.2, 0.3, 0.4]), "b": np.array([0.8, 0.9, 1.0])}
  point, lo, hi = stats.aggregate_ci(scores, stats.mean, n_boot=500, seed=0)
  assert point == pytest.approx(np.mean([0.1, 0.2, 0.3, 0.4, 0.8, 0.9, 1.0]))
  assert lo <= point <= hi


def test_performance_profile_fractions():
  scores = {"a": np.array([0.2, 0.6]), "b": np.array([0.9, 0.9])}
  frac, lo, hi = stats.performance_profile(scores, [0.0, 0.5, 0.95], n_boot=100)
  np.testing.assert_allclose(frac, [1.0, 0.75, 0.0])
  assert np.all(lo <= frac) and np.all(frac <= hi)


def test_interpolation_never_extrapolates():
  y = stats.interpolate([10.0, 20.0], [1.0, 3.0], [0.0, 10.0, 15.0, 20.0, 25.0])
  np.testing.assert_allclose(y, [np.nan, 1.0, 2.0, 3.0, np.nan])


def test_curve_band_needs_two_seeds():
  ys = np.array([[1.0, 2.0, 3.0], [3.0, 4.0, np.nan]])
  mean, lo, hi, count = stats.curve_band(ys, n_boot=200)
  np.testing.assert_allclose(mean, [2.0, 3.0, 3.0])
  np.testing.assert_array_equal(count, [2, 2, 1])
  assert np.isnan(lo[2]) and np.isnan(hi[2])
  assert lo[0] <= 2.0 <= hi[0]


def test_normalisation_dm_control_only():
  assert stats.max_return("walker_walk") == 1000.0
  assert stats.max_return("hopper") is None  # Brax: no fixed maximum
  assert stats.normalize_scores({"walker_walk": [500.0], "ant": [3000.0]}) == \
      {"walker_walk": pytest.approx([0.5])}


# --- loading ---------------------------------------------------------------------------------

def test_torn_last_line_tolerated(tmp_path):
  d = make_run(tmp_path, "r0")
  with open(d / "metrics.jsonl", "a") as f:
    f.write('{"schema_version": 1, "actor_st')
  (run,) = load_runs([tmp_path])
  assert run.evals()[1].tolist() == [100.0, 400.0, 800.0]


def test_malformed_middle_line_names_file_and_line(tmp_path):
  d = make_run(tmp_path, "r0")
  lines = (d / "metrics.jsonl").read_text().splitlines()
  lines[2] = "{not json"
  (d / "metrics.jsonl").write_text("\n".join(lines) + "\n")
  with pytest.raises(LogFormatError, match=r"metrics\.jsonl:3:"):
    report.build_report([tmp_path], tmp_path / "out")


def test_empty_inputs_raise(tmp_path):
  with pytest.raises(LogFormatError):
    report.build_report([], tmp_path / "out")
  (tmp_path / "empty").mkdir()
  with pytest.raises(LogFormatError, match="no run directories"):
    report.build_report([tmp_path / "empty"], tmp_path / "out")
  assert report.report_main([str(tmp_path / "empty"), "-o", str(tmp_path / "out")]) == 2


def test_a_seed_found_twice_is_refused(tmp_path):
  """A rerun beside its original (or two settings under one variant name) would count one
  seed twice: the error names both directories; another seed or variant is fine."""
  make_run(tmp_path / "a", "r0")
  make_run(tmp_path / "a", "r1", seed=1)
  make_run(tmp_path / "b", "r0", variant="d3pg")
  assert len(load_runs([tmp_path])) == 3
  make_run(tmp_path / "b", "rerun")
  with pytest.raises(LogFormatError, match=r"rerun and .*a/r0 are both cartpole_swingup / "
                     r"mjx / d4pg / seed 0; a seed counts once"):
    load_runs([tmp_path])
  assert report.report_main([str(tmp_path), "-o", str(tmp_path / "out")]) == 2


def test_return_at_budget_ignores_runs_short_of_it(tmp_path):
  make_run(tmp_path, "done", returns=(100.0, 200.0, 300.0))
  make_run(tmp_path, "short", seed=1, returns=(100.0,), status="running")
  done, short = load_runs([tmp_path])
  assert return_at_budget(done, "actor_steps", 120_000) == 200.0
  assert np.isnan(return_at_budget(short, "actor_steps", 120_000))


def test_return_at_budget_over_the_last_evaluations(tmp_path):
  """Evaluations at 50 k, 100 k, 150 k, 200 k steps: 100, 200, 600, 400."""
  make_run(tmp_path, "r", returns=(100.0, 200.0, 600.0, 400.0))
  (run,) = load_runs([tmp_path])
  assert return_at_budget(run, "actor_steps", 160_000, last=2) == 400.0  # (200 + 600) / 2
  assert return_at_budget(run, "actor_steps", 200_000, last=3) == 400.0  # (200 + 600 + 400) / 3
  assert return_at_budget(run, "actor_steps", 60_000, last=3) == 100.0  # only one so far
  with pytest.raises(ValueError, match="last must be >= 1"):
    return_at_budget(run, "actor_steps", 60_000, last=0)


# --- report ----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def runs_root(tmp_path_factory):
  root = tmp_path_factory.mktemp("runs")
  finals = {0: 700.0, 1: 800.0, 2: 900.0}
  for seed, final in finals.items():
    make_run(root, f"d4pg_s{seed}", seed=seed, returns=(100.0, 500.0, final))
    make_run(root, f"ddpg_s{seed}", seed=seed, variant="ddpg", algo="ddpg",
             returns=(50.0, 100.0, 150.0 + seed))
    make_run(root, f"walker_s{seed}", task="walker_walk", seed=seed, returns=(200.0, 950.0))
    make_run(root, f"n1_s{seed}", seed=seed, variant="d4pg_n1_uniform",
             algo_config={"n_step": 1, "prioritized": False, "critic": "categorical"},
             returns=(80.0, 300.0, 600.0))
    make_run(root, f"mog_s{seed}", seed=seed, variant="d4pg_mog",
             algo_config={"n_step": 5, "prioritized": True, "critic": "mixture_of_gaussians"},
             returns=(90.0, 450.0, 750.0))
  make_run(root, "xss", variant="<script>alert(1)</script>", algo="d4pg", returns=(1.0, 2.0),
           status="running")
  return root


@pytest.fixture(scope="module")
def built(runs_root, tmp_path_factory):
  before = tree_digest(runs_root)
  out = tmp_path_factory.mktemp("out")
  index = report.build_report([runs_root], out)
  assert tree_digest(runs_root) == before, "the report modified its inputs"
  return index


def test_final_return_table_mean_and_ci(runs_root):
  runs = load_runs([runs_root])
  header, rows = report.final_return_table(runs)
  row = next(r for r in rows if r[:2] == ["cartpole_swingup", "d4pg"])
  assert row[2] == "3" and row[3] == "800.0"
  point, lo, hi = stats.bootstrap_ci([700.0, 800.0, 900.0])
  assert row[4] == f"[{lo:.1f}, {hi:.1f}]"
  assert 700.0 <= lo < 800.0 < hi <= 900.0
  # Each seed's evals are 100, 500, final: its last 3 average (600 + final) / 3.
  assert header[5] == "last 3 evals mean" and row[5] == "466.7"
  point, lo, hi = stats.bootstrap_ci([1300. / 3, 1400. / 3, 1500. / 3])
  assert row[6] == f"[{lo:.1f}, {hi:.1f}]"
  walker = next(r for r in rows if r[:2] == ["walker_walk", "d4pg"])
  assert walker[5] == "575.0"  # two evals, 200 and 950: both averaged


def test_final_returns_of_the_last_evaluations(runs_root):
  runs = [r for r in load_runs([runs_root])
          if r.variant == "d4pg" and r.task == "cartpole_swingup"]
  np.testing.assert_allclose(sorted(final_returns(runs)), [700., 800., 900.])
  np.testing.assert_allclose(sorted(final_returns(runs, 2)), [600., 650., 700.])
  with pytest.raises(ValueError, match="last must be >= 1, got 0"):
    final_returns(runs, 0)


def test_final_returns_leave_out_the_untrained_evaluation():
  """Evals at steps 0, 40k, 60k of 0, 700, 800: the last 3 after step 0 are 700 and 800; a
  run evaluated only at step 0 still has that one."""
  def run(points):
    return Run(path=pathlib.Path("r"), config={}, meta={}, metrics=[
        {"actor_steps": x, "wall_clock_s": x / 1e3, "eval_return_mean": y} for x, y in points])
  short = run([(0, 0.), (40_000, 700.), (60_000, 800.)])
  np.testing.assert_allclose(final_returns([short], 3), [750.])
  np.testing.assert_allclose(final_returns([short]), [800.])
  np.testing.assert_allclose(final_returns([run([(0, 5.)])], 3), [5.])


def test_threshold_table(runs_root):
  runs = load_runs([runs_root])
  _, rows = report.threshold_table(runs, report.DEFAULT_THRESHOLDS)
  d4pg = next(r for r in rows if r[:2] == ["cartpole_swingup", "d4pg"])
  # Mean curve: 100, 500, 800 at 10, 20, 30 s -> reaches 800 at 30 s, crossing after the
  # evaluation at 20 s; seeds 1 and 2 reach it at 30 s, their last, seed 0 (700) never.
  assert d4pg[3:] == ["30.0", "20.0", "30.0", "150000", "2/3",
                      "– / –, 30.0 / 30.0, 30.0 / 30.0"]
  walker = next(r for r in rows if r[0] == "walker_walk")
  assert walker[3:] == ["20.0", "10.0", "20.0", "100000", "3/3",
                        "20.0 / 20.0, 20.0 / 20.0, 20.0 / 20.0"]


def test_threshold_table_says_where_a_swinging_curve_held(tmp_path):
  """Evaluations at 10, 20, 30, 40 s: the mean curve first reaches 800 at 10 s, falls back at
  20 s and stays above from 30 s; one that ends below never held."""
  make_run(tmp_path, "swing", variant="swing", returns=(900.0, 100.0, 850.0, 900.0))
  make_run(tmp_path, "fell", variant="fell", returns=(100.0, 900.0, 700.0))
  _, rows = report.threshold_table(load_runs([tmp_path]), {"cartpole_swingup": 800.0})
  cells = {r[1]: r[3:6] + r[8:] for r in rows}
  assert cells == {"swing": ["10.0", "–", "30.0", "10.0 / 30.0"],
                   "fell": ["20.0", "10.0", "–", "20.0 / –"]}


def test_mean_fall_and_late_falls_by_hand(tmp_path):
  assert stats.mean_fall([100, 300, 200, 200]) == 100.0 / 3  # falls 0, 100, 0
  assert stats.mean_fall([100, 500, 900]) == 0.0  # a climb, however steep, is no fall
  assert np.isnan(stats.mean_fall([5.0]))
  # Evaluations at 50 k .. 200 k steps: the second half (from 100 k) is 900, 500, 800, which
  # falls 400 and then climbs; one whose second half holds a single point is left out.
  make_run(tmp_path, "a", returns=(100.0, 900.0, 500.0, 800.0))
  make_run(tmp_path, "b", seed=1, returns=(100.0, 800.0, 800.0, 800.0))
  make_run(tmp_path, "c", seed=2, returns=(300.0,))
  np.testing.assert_allclose(late_falls(load_runs([tmp_path])), [200.0, 0.0])
  header, rows = report.final_return_table(load_runs([tmp_path]))
  assert header[7] == "late fall" and rows[0][7] == "100.0"  # seeds a and b; c has no pair
  assert rows[0][2] == "3"  # c still counts for the returns


def test_held_from():
  assert stats.held_from([0, 10, 20, 30, 40], [5, 90, 50, 85, 95], 80) == 30.0
  assert stats.held_from([10, 20], [90, 95], 80) == 10.0  # from the first point
  assert np.isnan(stats.held_from([10, 20], [90, 60], 80))  # ended below
  assert np.isnan(stats.held_from([10, 20], [90, np.nan], 80))  # no last value: not held
  assert np.isnan(stats.held_from([], [], 80))


def test_point_before_crossing():
  assert stats.point_before_crossing([0, 10, 20, 30], [5, 50, 90, 70], 80) == 10.0
  assert np.isnan(stats.point_before_crossing([10, 20], [90, 95], 80))  # at the first point
  assert np.isnan(stats.point_before_crossing([10, 20], [50, 60], 80))  # never


def test_crossing_interval_and_ratio_range_by_hand():
  assert stats.crossing_interval([10, 20, 30], [100, 500, 800], 800) == (20.0, 30.0)
  assert stats.crossing_interval([10, 20], [900, 950], 800) == (0.0, 10.0)  # at the first
  assert stats.crossing_interval([10, 20], [100, 200], 800) == (20.0, np.inf)  # after the last
  assert stats.ratio_range((12.0, 24.0), (20.0, 30.0)) == (0.4, 1.2)
  assert stats.ratio_range((0.0, 10.0), (30.0, np.inf)) == (0.0, 10.0 / 30.0)
  assert stats.ratio_range((20.0, np.inf), (20.0, 30.0)) == (20.0 / 30.0, np.inf)
  lo, hi = stats.ratio_range((20.0, np.inf), (30.0, np.inf))  # neither reached
  assert lo == 0.0 and hi == np.inf


def test_anchor_ratio_table_claims_only_what_the_grids_bound(tmp_path):
  """Brax SAC crossed 800 in (20, 30] s. A variant's ratio to it is "met" only where its whole
  range is at most 0.5x, "missed" where all of it is at or above, else "open"; a variant on
  another device is not paired, and an anchor that never got there still bounds the ratio."""
  make_run(tmp_path, "sac", variant="brax_sac", algo="sac")
  make_run(tmp_path, "fast", variant="fast", returns=(900.0,))  # (0, 10]: 0-0.5x
  make_run(tmp_path, "mid", variant="mid", returns=(100.0, 850.0), secs_per_eval=12.0)
  make_run(tmp_path, "slow", variant="slow", returns=(100.0, 200.0, 300.0, 850.0),
           secs_per_eval=20.0)  # (60, 80]: 2-4x
  make_run(tmp_path, "never", variant="never", returns=(100.0, 200.0))  # after 20 s
  make_run(tmp_path, "gpu", variant="gpu", returns=(900.0,), device="NVIDIA H100")
  make_run(tmp_path, "ppo", task="walker_walk", variant="brax_ppo", algo="ppo",
           returns=(100.0, 200.0, 300.0))  # never 900: after 30 s
  make_run(tmp_path, "walker", task="walker_walk", variant="d4pg", returns=(950.0,))
  header, rows = report.anchor_ratio_table(load_runs([tmp_path]), report.DEFAULT_THRESHOLDS)
  got = {(r[0], r[1]): dict(zip(header, r)) for r in rows}
  assert sorted(got) == [("cartpole_swingup", v) for v in ("fast", "mid", "never", "slow")] + \
      [("walker_walk", "d4pg")]
  cols = ("wall-clock s", "anchor s", "ratio", "range", "<= 0.5x")
  expected = {"fast": ("10.0", "30.0", "0.33", "0.00-0.50", "met"),
              "mid": ("24.0", "30.0", "0.80", "0.40-1.20", "open"),
              "slow": ("80.0", "30.0", "2.67", "2.00-4.00", "missed"),
              "never": ("–", "30.0", "–", "0.67-inf", "missed")}
  for variant, values in expected.items():
    assert tuple(got["cartpole_swingup", variant][c] for c in cols) == values, variant
  assert tuple(got["walker_walk", "d4pg"][c] for c in cols) == \
      ("10.0", "–", "–", "0.00-0.33", "met")
  assert {r["anchor"] for r in got.values()} == {"brax_sac", "brax_ppo"}


def test_anchor_ratio_table_counts_the_machines_of_a_pair(tmp_path):
  """Two machines of one card differ by 10-30 %: the table says how many a pair spans. SAC's
  seeds on machines A and B against D4PG on A (session 40's walker_walk) span 2; D3PG and
  SAC's seed 0 alone, both on A, 1; a run that records no machine makes it "?"."""
  gpu = {"device": "NVIDIA H200"}
  on = lambda *uuids: {"device_uuids": list(uuids)}  # noqa: E731
  make_run(tmp_path, "sac0", variant="brax_sac", algo="sac", meta=on("GPU-a"), **gpu)
  make_run(tmp_path, "sac1", variant="brax_sac", algo="sac", seed=1, meta=on("GPU-b"), **gpu)
  make_run(tmp_path, "ppo", variant="brax_ppo", algo="ppo", meta=on("GPU-a"), **gpu)
  make_run(tmp_path, "d4pg", variant="d4pg", returns=(900.0,), meta=on("GPU-a"), **gpu)
  make_run(tmp_path, "old", variant="old", returns=(900.0,), **gpu)
  header, rows = report.anchor_ratio_table(load_runs([tmp_path]), report.DEFAULT_THRESHOLDS)
  machines = {(r[1], r[2]): dict(zip(header, r))["machines"] for r in rows}
  assert machines == {("d4pg", "brax_sac"): "2", ("d4pg", "brax_ppo"): "1",
                      ("old", "brax_sac"): "?", ("old", "brax_ppo"): "?"}


def test_anchor_ratio_table_says_how_many_seeds_shared_each_program(tmp_path):
  """D4PG's 3 seeds vmapped in one program share its card, a Brax anchor's seed has it alone
  (session 45): the pair's seeds per program, ours then the anchor's."""
  make_run(tmp_path, "sac", variant="brax_sac", algo="sac")
  for seed in range(3):
    make_run(tmp_path, f"vmapped{seed}", variant="d4pg", seed=seed, returns=(900.0,),
             meta={"program_seeds": 3})
  make_run(tmp_path, "alone", variant="d4pg_1seed", returns=(900.0,), meta={"program_seeds": 1})
  make_run(tmp_path, "unknown", variant="old", returns=(900.0,))  # no program_seeds, no vmap
  header, rows = report.anchor_ratio_table(load_runs([tmp_path]), report.DEFAULT_THRESHOLDS)
  seeds = {r[1]: dict(zip(header, r))["seeds / program"] for r in rows}
  assert seeds == {"d4pg": "3; 1", "d4pg_1seed": "1; 1", "old": "?; 1"}


def test_throughput_table_compile_columns(tmp_path):
  """Compile time in all, and the training iteration's, averaged over seeds; a log older than
  ``compile_step_s`` shows "–" for it."""
  for seed in (0, 1):
    make_run(tmp_path, f"new{seed}", seed=seed,
             fields={"compile_s": 5.0 + seed, "compile_step_s": 2.0 + 2 * seed})
  make_run(tmp_path, "old", variant="d3pg")
  header, rows = report.throughput_table(load_runs([tmp_path]))
  by_variant = {r[1]: dict(zip(header, r)) for r in rows}
  assert by_variant["d4pg"]["compile s"] == "5.5"
  assert by_variant["d4pg"]["step compile s"] == "3.0"
  assert by_variant["d3pg"]["compile s"] == "5.0"
  assert by_variant["d3pg"]["step compile s"] == "–"


def test_throughput_table_per_device_counts_the_seeds_of_a_program(tmp_path):
  """Seeds vmapped in one program share its card; a Brax anchor has its card to itself. A log
  before session 41 counts its siblings (3 here: 3 x 5 000); meta's program_seeds, over its
  devices, wins (2 x 4 000 / 2); one that says neither shows "?" and "–"."""
  def with_run(d, **run):
    write_json_atomic(d / "config.json", {**read_json(d / "config.json"), "run": run})
  for seed in range(3):
    with_run(make_run(tmp_path / "call1", f"d4pg{seed}", seed=seed), vmap_seeds=True)
  make_run(tmp_path / "call1", "ppo", variant="brax_ppo", algo="ppo", env_steps_per_s=2e4)
  for seed in range(2):
    with_run(make_run(tmp_path / "call2", f"d3pg{seed}", variant="d3pg", seed=seed,
                      env_steps_per_s=4000.0, meta={"program_seeds": 2, "devices": 2}),
             vmap_seeds=True)
  with_run(make_run(tmp_path / "call2", "serial", variant="serial"), vmap_seeds=False)
  make_run(tmp_path / "call2", "old", variant="old")
  header, rows = report.throughput_table(load_runs([tmp_path]))
  got = {r[1]: (dict(zip(header, r))["seeds / program"],
                dict(zip(header, r))["env steps/s per device"]) for r in rows}
  assert got == {"d4pg": ("3", "15000"), "brax_ppo": ("1", "20000"), "d3pg": ("2", "4000"),
                 "serial": ("1", "5000"), "old": ("?", "–")}


def test_throughput_table_names_each_cpu_host(tmp_path):
  """A cell whose seeds ran on two CPU hosts lists both, each by model, cores and widest ISA;
  a run whose meta.json predates the host fields is plain "cpu"."""
  for seed, isa in enumerate((["fma", "avx", "avx2", "avx512f"], ["fma", "avx", "avx2"])):
    d = make_run(tmp_path, f"d4pg{seed}", seed=seed)
    meta = read_json(d / "meta.json")
    write_json_atomic(d / "meta.json", {**meta, "cpu_model": "Xeon", "cpu_count": 2,
                                        "cpu_isa": isa})
  make_run(tmp_path, "old", variant="d3pg")
  header, rows = report.throughput_table(load_runs([tmp_path]))
  by_variant = {r[1]: dict(zip(header, r)) for r in rows}
  assert by_variant["d4pg"]["device"] == "cpu (Xeon, 2 cores, avx2), cpu (Xeon, 2 cores, avx512f)"
  assert by_variant["d3pg"]["device"] == "cpu"


def test_return_at_time_table(tmp_path):
  """Returns at whole minutes: the last eval at or before each point, mean and CI over seeds;
  a variant whose runs stopped short of a point shows a dash there."""
  for seed, final in enumerate((700.0, 800.0, 900.0)):  # evals at 60, 120, 180 s
    make_run(tmp_path, f"d4pg_s{seed}", seed=seed, returns=(100.0 + seed, 500.0, final),
             secs_per_eval=60.0)
  make_run(tmp_path, "ppo_s0", variant="ppo", algo="ppo", returns=(50.0,), secs_per_eval=60.0,
           status="running")
  header, rows = report.return_at_time_table(load_runs([tmp_path]))
  assert header == ["task", "variant", "1 min", "2 min"]  # the longest run: 180 s
  d4pg = next(r for r in rows if r[1] == "d4pg")
  point, lo, hi = stats.bootstrap_ci([100.0, 101.0, 102.0])
  assert d4pg[2] == f"101.0 [{lo:.1f}, {hi:.1f}]"
  assert d4pg[3] == "500.0 [500.0, 500.0]"
  ppo = next(r for r in rows if r[1] == "ppo")
  assert ppo[2:] == ["50.0 [50.0, 50.0]", "–"]  # still running at 60 s: no 2-min value


def test_return_at_time_table_counts_a_final_evaluation_just_past_the_minute(tmp_path):
  """A one-minute run ends at the first iteration past 60 s: its evaluation at 60.4 s (0.7 %
  past) is its 1-min value. One at 61.2 s (2 % past, as an anchor's first evaluation past its
  budget) is not, and its 30.6 s value stands."""
  make_run(tmp_path, "d4pg_s0", returns=(300.0, 700.0), secs_per_eval=30.2)
  make_run(tmp_path, "sac_s0", variant="brax_sac", algo="brax_sac", returns=(400.0, 800.0),
           secs_per_eval=30.6)
  header, rows = report.return_at_time_table(load_runs([tmp_path]))
  assert header == ["task", "variant", "1 min"]
  by_variant = {r[1]: r[2] for r in rows}
  assert by_variant == {"d4pg": "700.0 [700.0, 700.0]", "brax_sac": "400.0 [400.0, 400.0]"}


def test_aggregates_and_probability_of_improvement(runs_root):
  scores, skipped = report.normalised_scores(load_runs([runs_root]))
  assert skipped == []
  _, rows = report.aggregate_table(scores)
  ddpg = next(r for r in rows if r[0] == "ddpg")
  assert ddpg[5].startswith("0.00")  # DDPG is dominated by D4PG on cartpole


def test_aggregates_of_the_last_evaluations(runs_root):
  """d4pg's cartpole runs end 700 / 800 / 900 after 500: their last-2 means are 600 / 650 /
  700, normalised by 1000; walker_walk's (200, 950) give 575."""
  scores, _ = report.normalised_scores(load_runs([runs_root]), last=2)
  np.testing.assert_allclose(sorted(scores["d4pg"]["cartpole_swingup"]), [0.6, 0.65, 0.7])
  np.testing.assert_allclose(scores["d4pg"]["walker_walk"], [0.575] * 3)


def test_report_outputs(built):
  out = built.parent
  assert built.name == "index.html" and built.stat().st_size > 1000
  summary = (out / "summary.md").read_text()
  assert summary.startswith("# d4pg-bench report")
  assert "`evaluations.csv`" in summary
  assert (out / "evaluations.csv").read_text().startswith(",".join(report.EVALUATION_COLUMNS))
  assert "## Aggregates over tasks (normalised mean of each run's last 3 evaluations)" in summary
  for name in ("returns_vs_wall_clock_s", "returns_vs_actor_steps", "critic_comparison",
               "performance_profile"):
    for ext in ("png", "svg"):
      assert (out / f"{name}.{ext}").stat().st_size > 1000, name
  text = built.read_text()
  assert "<script>" not in text
  assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
  # Each figure shows from the PNG beside the page, which the report wrote.
  shown = re.findall(r'<img alt="[^"]*" src="([^"]+)">', text)
  assert shown and all((out / src).stat().st_size > 1000 for src in shown), shown
  assert "data:" not in text
  assert "http://" not in text and "https://" not in text


def test_evaluations_csv_has_every_evaluation_of_every_run(tmp_path):
  """Two runs of 3 evaluations each: 6 rows in log order, each with its run's identity; the
  training lines between evaluations are not rows, and a missing std is an empty cell."""
  make_run(tmp_path / "runs", "a", seed=1, device="NVIDIA H200", meta={"device_uuids": ["G1"]})
  b = make_run(tmp_path / "runs", "b", task="walker_walk", variant="d4pg_r4m",
               returns=(250.0, 950.0), steps_per_eval=400_000, secs_per_eval=7.5)
  append_jsonl(b / "metrics.jsonl", {"actor_steps": 1_200_000, "learner_steps": None,
                                     "wall_clock_s": 22.5, "eval_return_mean": 960.0})
  report.write_evaluations(load_runs([tmp_path / "runs"]), tmp_path / "e.csv")
  with open(tmp_path / "e.csv", newline="") as f:
    rows = list(csv.DictReader(f))
  assert list(rows[0]) == list(report.EVALUATION_COLUMNS)
  got = [(r["run"], r["task"], r["variant"], r["seed"], r["device"], r["machine"],
          r["actor_steps"], r["wall_clock_s"], r["eval_return_mean"], r["eval_return_std"])
         for r in rows]
  assert got == [
      ("a", "cartpole_swingup", "d4pg", "1", "NVIDIA H200", "G1", "50000", "10.0", "100.0", "1.0"),
      ("a", "cartpole_swingup", "d4pg", "1", "NVIDIA H200", "G1", "100000", "20.0", "400.0",
       "1.0"),
      ("a", "cartpole_swingup", "d4pg", "1", "NVIDIA H200", "G1", "150000", "30.0", "800.0",
       "1.0"),
      ("b", "walker_walk", "d4pg_r4m", "0", "cpu", "", "400000", "7.5", "250.0", "1.0"),
      ("b", "walker_walk", "d4pg_r4m", "0", "cpu", "", "800000", "15.0", "950.0", "1.0"),
      ("b", "walker_walk", "d4pg_r4m", "0", "cpu", "", "1200000", "22.5", "960.0", ""),
  ]


def test_report_main(runs_root, tmp_path, capsys):
  assert report.report_main([str(runs_root), "-o", str(tmp_path / "o"),
                             "--threshold", "walker_walk=500"]) == 0
  assert "| walker_walk | d4pg | 500 |" in (tmp_path / "o" / "summary.md").read_text()


def test_report_without_svg_writes_and_names_only_the_pngs(runs_root, tmp_path):
  """``--no-svg`` (the committed results' reports: their SVGs filled the device's transfer)
  writes each figure as PNG alone, and neither the page nor the summary names an SVG."""
  out = tmp_path / "o"
  assert report.report_main([str(runs_root), "-o", str(out), "--no-svg"]) == 0
  assert not list(out.glob("*.svg")) and len(list(out.glob("*.png"))) >= 3
  assert ".svg" not in (out / "index.html").read_text()
  summary = (out / "summary.md").read_text()
  assert ".svg" not in summary and "- performance_profile: `performance_profile.png`" in summary


def test_svg_figures_keep_their_text_as_text(tmp_path):
  """An SVG's labels are <text>, not glyph paths: a paper restyles them in its own font."""
  make_run(tmp_path, "a")
  fig = figures.return_grid(load_runs([tmp_path]), "actor_steps", "t")
  _, svg = figures.save_figure(fig, tmp_path / "figs", "f")
  text = svg.read_text()
  assert ">actor steps</text>" in text


def test_figure_marks_unfinished_runs(tmp_path):
  make_run(tmp_path, "a", status="running")
  make_run(tmp_path, "b", seed=1)
  fig = figures.return_grid(load_runs([tmp_path]), "actor_steps", "t")
  labels = [t.get_text() for t in fig.legends[0].get_texts()]
  assert labels == ["d4pg (running)"]
  png, svg = figures.save_figure(fig, tmp_path / "figs", "f")
  assert png.stat().st_size > 0 and svg.stat().st_size > 0


def test_figure_legend_has_one_entry_per_variant_whatever_its_status_per_task(tmp_path):
  """A variant finished on one task and interrupted on another (session 38's campaign): one
  legend entry, named by its unfinished run, not one per panel."""
  make_run(tmp_path, "a", task="cheetah_run")
  make_run(tmp_path, "b", task="walker_walk", status="interrupted")
  fig = figures.return_grid(load_runs([tmp_path]), "actor_steps", "t")
  assert [t.get_text() for t in fig.legends[0].get_texts()] == ["d4pg (interrupted)"]


def test_critic_comparison_tells_every_variant_apart_and_keeps_its_legend_inside(tmp_path):
  """Two variants per critic on one task: four distinct (colour, dashes), one colour per
  critic, the headline d4pg solid; the long labels' legend lies within the 4-inch figure."""
  mog, cat = {"critic": "mixture_of_gaussians"}, {"critic": "categorical"}
  for variant, cfg in [("d4pg", cat), ("d4pg_n1_uniform", cat), ("d4pg_mog", mog),
                       ("d4pg_mog_support", mog)]:
    make_run(tmp_path, variant, variant=variant, algo_config=cfg)
  [(name, fig)] = figures.critic_comparison(load_runs([tmp_path]))
  assert name == "critic_comparison"
  lines = {l.get_label(): (l.get_color(), l.get_linestyle())
           for l in fig.axes[0].get_lines() if not l.get_label().startswith("_")}
  assert len(set(lines.values())) == 4
  assert lines["d4pg [categorical]"] == ("#4b0082", "-")
  assert lines["d4pg_n1_uniform [categorical]"][0] == "#4b0082"
  assert {lines[k][0] for k in lines if "mixture" in k} == {"#1f77b4"}
  fig.canvas.draw()
  box = fig.legends[0].get_window_extent()
  assert 0 <= box.x0 and box.x1 <= fig.bbox.width and 0 <= box.y0, (box, fig.bbox)


def test_look_alike_variants_get_markers_and_keep_their_style_in_every_panel(tmp_path):
  """d4pg_b4096 and d4pg_k128 share the paper's style (D4PG, N = 5, prioritized): the first
  keeps the plain line, the second adds a marker, in both panels. Variants of an algorithm
  without a fixed style take their colour from their place among the figure's labels, not
  the panel's: two variants alone in their panels do not share one."""
  for task in ("walker_walk", "cheetah_run"):
    for variant in ("d4pg_b4096", "d4pg_k128"):
      make_run(tmp_path, f"{variant}_{task}", variant=variant, task=task)
  make_run(tmp_path, "other_a", variant="other_a", algo="other", task="walker_walk")
  make_run(tmp_path, "other_b", variant="other_b", algo="other", task="cheetah_run")
  fig = figures.return_grid(load_runs([tmp_path]), "actor_steps", "t")
  per_panel = [{l.get_label(): (l.get_color(), l.get_linestyle(), l.get_marker())
                for l in ax.get_lines() if not l.get_label().startswith("_")}
               for ax in fig.axes]
  assert per_panel[0]["d4pg_b4096"] == per_panel[1]["d4pg_b4096"] == ("#4b0082", "-", "None")
  assert per_panel[0]["d4pg_k128"] == per_panel[1]["d4pg_k128"] == ("#4b0082", "-", "^")
  other = [p[k][0] for p in per_panel for k in p if k.startswith("other")]
  assert len(other) == 2 and other[0] != other[1]
  # Every seed ran to the end, so each faint stretch (seeds stopped) is empty: the marked
  # ones must still draw (a fractional markevery on a line with no point raised in matplotlib).
  png, _ = figures.save_figure(fig, tmp_path / "figs", "f")
  assert png.stat().st_size > 0


def test_variant_style_follows_the_papers_conventions(tmp_path):
  """D4PG purple, its mixture critic blue, D3PG orange; uniform light, N = 1 dashed."""
  cases = [("d4pg", "d4pg", {"critic": "categorical"}, ("#4b0082", "-", 2.8)),
           ("d4pg_mog", "d4pg", {"critic": "mixture_of_gaussians"}, ("#1f77b4", "-", 1.5)),
           ("d3pg_n1_uniform", "d3pg", {"critic": "scalar", "n_step": 1, "prioritized": False},
            ("#f5a05a", "--", 1.5))]
  for variant, algo, cfg, want in cases:
    make_run(tmp_path, variant, variant=variant, algo=algo, algo_config=cfg)
  for run in load_runs([tmp_path]):
    style = figures.variant_style(run)
    want = next(w for v, _, _, w in cases if v == run.variant)
    assert (style["color"], style["linestyle"], style["linewidth"]) == want, run.variant


def test_report_is_reproducible(runs_root, built, tmp_path):
  again = report.build_report([runs_root], tmp_path / "again")
  assert again.read_text() == built.read_text()


@pytest.mark.skipif(not CHROMIUM.exists(), reason="needs /usr/bin/chromium")
def test_index_html_loads_in_chromium_without_console_errors(built, tmp_path):
  cmd = [str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr",
         "--v=0", "--dump-dom", built.as_uri()]
  proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
  assert proc.returncode == 0, proc.stderr[-2000:]
  assert "d4pg-bench report" in proc.stdout
  console = [l for l in proc.stderr.splitlines() if "CONSOLE" in l or "Uncaught" in l]
  assert not console, "\n".join(console)


# --- check -----------------------------------------------------------------------------------

def write_thresholds(path, body):
  path.write_text(body)
  return str(path)


_ENTRY = """[[cpu]]
benchmark = "quick"
task = "cartpole_swingup"
variant = "d4pg"
metric = "eval_return_at"
budget_actor_steps = 100000
bound = {bound}
direction = "min"
"""


def test_check_pass_fail_and_missing(runs_root, tmp_path, capsys):
  # d4pg at 100k actor steps: 500 for every seed.
  ok = write_thresholds(tmp_path / "ok.toml", _ENTRY.format(bound=450))
  assert check.check_main([str(runs_root), "--thresholds", ok]) == 0
  assert "PASS" in capsys.readouterr().out
  bad = write_thresholds(tmp_path / "bad.toml", _ENTRY.format(bound=550))
  assert check.check_main([str(runs_root), "--thresholds", bad, "--section", "cpu"]) == 1
  assert "FAIL" in capsys.readouterr().out
  gone = write_thresholds(tmp_path / "gone.toml",
                          _ENTRY.format(bound=1).replace('"d4pg"', '"nope"'))
  assert check.check_main([str(runs_root), "--thresholds", gone]) == 2
  err = capsys.readouterr().err
  assert "no matching runs" in err and "nope" in err


def test_check_a_failed_bound_outranks_a_missing_run(runs_root, tmp_path, capsys):
  gone = _ENTRY.format(bound=1).replace('"d4pg"', '"nope"')
  both = write_thresholds(tmp_path / "both.toml", _ENTRY.format(bound=550) + "\n" + gone)
  assert check.check_main([str(runs_root), "--thresholds", both]) == 1
  out = capsys.readouterr().out
  assert "FAIL" in out and "MISSING" in out


def test_check_skip_missing_checks_what_ran(runs_root, tmp_path, capsys):
  """A folder with part of a benchmark: its thresholds pass or fail as usual, and those no
  run matches are named in one note instead of failing the check."""
  gone = _ENTRY.format(bound=1).replace('"d4pg"', '"nope"')
  part = write_thresholds(tmp_path / "part.toml", _ENTRY.format(bound=450) + "\n" + gone)
  assert check.check_main([str(runs_root), "--thresholds", part]) == 2
  capsys.readouterr()
  assert check.check_main([str(runs_root), "--thresholds", part, "--skip-missing"]) == 0
  out = capsys.readouterr().out
  assert ("skipped 1 threshold(s) that no run matches: "
          "cartpole_swingup/nope eval_return_at(actor_steps=100000)") in out
  assert "PASS" in out and "MISSING" not in out
  bad = write_thresholds(tmp_path / "bad.toml", _ENTRY.format(bound=550) + "\n" + gone)
  assert check.check_main([str(runs_root), "--thresholds", bad, "--skip-missing"]) == 1
  only_gone = write_thresholds(tmp_path / "gone.toml", gone)
  assert check.check_main([str(runs_root), "--thresholds", only_gone, "--skip-missing"]) == 2
  assert "no thresholds to check" in capsys.readouterr().err


def test_check_last_evals_reads_each_seeds_plateau(runs_root, tmp_path, capsys):
  """d4pg's three seeds evaluate 100, 500, then 700 / 800 / 900 at 50 k, 100 k, 150 k steps:
  at 150 k their last two average 600 / 650 / 700, whose mean over seeds is 650 (the last
  evaluations alone: 800). A bad last_evals is a one-line error."""
  entry = _ENTRY.replace("100000", "150000")
  last2 = write_thresholds(tmp_path / "l2.toml", entry.format(bound=650).replace(
      "direction", "last_evals = 2\ndirection"))
  assert check.check_main([str(runs_root), "--thresholds", last2]) == 0
  assert "eval_return_at(actor_steps=150000, last 2)" in capsys.readouterr().out
  tight = write_thresholds(tmp_path / "t.toml", entry.format(bound=651).replace(
      "direction", "last_evals = 2\ndirection"))
  assert check.check_main([str(runs_root), "--thresholds", tight]) == 1
  capsys.readouterr()
  for bad in ("0", "1.5", '"3"'):
    path = write_thresholds(tmp_path / "bad.toml", entry.format(bound=1).replace(
        "direction", f"last_evals = {bad}\ndirection"))
    assert check.check_main([str(runs_root), "--thresholds", path]) == 2
    assert "last_evals must be a whole number >= 1" in capsys.readouterr().err


def test_check_time_to_return_and_gpu_section(runs_root, tmp_path, capsys):
  body = """[[cpu]]
benchmark = "quick"
task = "walker_walk"
variant = "d4pg"
metric = "time_to_return"
return_threshold = 900
bound = 25
direction = "max"

[[gpu]]
benchmark = "quick"
task = "walker_walk"
variant = "d4pg"
metric = "time_to_return"
return_threshold = 900
bound = 25
direction = "max"
"""
  path = write_thresholds(tmp_path / "t.toml", body)
  assert check.check_main([str(runs_root), "--thresholds", path]) == 0
  assert "section gpu: skipped" in capsys.readouterr().out
  assert check.check_main([str(runs_root), "--thresholds", path, "--section", "gpu"]) == 2


def _rate_run(rows) -> Run:
  return Run(path=pathlib.Path("r"), config={}, meta={},
             metrics=[{"wall_clock_s": t, "env_steps_per_s": v} for t, v in rows])


def test_mean_rate_weighs_each_interval_by_its_seconds():
  """Steps over seconds: a wall-clock budget's last interval, one synced iteration long, no
  longer counts as much as a full one (session 40: 35.3 k read for a loop at 36.6 k)."""
  rows = [(0.0, None), (10.0, 100.0), (20.0, 100.0), (20.5, 20.0)]
  assert runs_lib.mean_rate(_rate_run(rows)) == pytest.approx((1000 + 1000 + 10) / 20.5)
  # An eval line at the same wall-clock as its train line adds no seconds, so no weight.
  assert runs_lib.mean_rate(_rate_run([(10.0, 50.0), (10.0, 50.0), (30.0, 80.0)])) == \
      pytest.approx((10 * 50 + 20 * 80) / 30)
  # Without a clock to weigh by, the plain mean; without a rate, NaN.
  assert runs_lib.mean_rate(_rate_run([(None, 10.0), (None, 30.0)])) == pytest.approx(20.0)
  assert np.isnan(runs_lib.mean_rate(_rate_run([(0.0, None), (5.0, float("nan"))])))


@pytest.mark.parametrize("secs_per_eval,expected", [(20.1, "800.0"), (20.4, "400.0")])
def test_check_wall_clock_budget_counts_the_final_evaluation_just_past_it(
    tmp_path, capsys, secs_per_eval, expected):
  """A one-minute run's final evaluation lands just past 60 s; check reads it at the minute as
  the report's fixed-minute table does (within ``WALL_CLOCK_SLACK``, 1 %): 60.3 s counts,
  61.2 s leaves the evaluation before it (session 40's finger_turn_hard read 611, not 738)."""
  make_run(tmp_path / "runs", "r", secs_per_eval=secs_per_eval, returns=(100.0, 400.0, 800.0))
  entry = _ENTRY.replace("budget_actor_steps = 100000", "budget_wall_clock_s = 60")
  path = write_thresholds(tmp_path / "t.toml", entry.format(bound=300))
  assert check.check_main([str(tmp_path / "runs"), "--thresholds", path]) == 0
  assert expected in capsys.readouterr().out


def test_check_env_steps_per_s_is_the_mean_over_seeds(tmp_path, capsys):
  root = tmp_path / "runs"
  for seed, rate in enumerate((4000.0, 6000.0)):
    make_run(root, f"s{seed}", seed=seed, env_steps_per_s=rate, device="NVIDIA H100")
  entry = """[[gpu]]
benchmark = "quick"
task = "cartpole_swingup"
variant = "d4pg"
metric = "env_steps_per_s"
bound = {bound}
direction = "min"
"""
  ok = write_thresholds(tmp_path / "ok.toml", entry.format(bound=4900))
  assert check.check_main([str(root), "--thresholds", ok]) == 0
  assert "5000.0" in capsys.readouterr().out
  slow = write_thresholds(tmp_path / "slow.toml", entry.format(bound=5100))
  assert check.check_main([str(root), "--thresholds", slow]) == 1


def test_check_refuses_a_variant_whose_seeds_ran_different_configs(tmp_path, capsys):
  """Seeds under one variant name but trained with a flag the others lacked give no value, and
  the message names the key and both runs; a key that only newer configs carry, and Brax's
  evaluation grid, are no disagreement."""
  root = tmp_path / "runs"
  base = {"n_step": 5, "num_evals": 20}
  make_run(root, "a", seed=0, algo_config=base)
  make_run(root, "b", seed=1, algo_config={**base, "actor_preactivation_penalty": 0.0,
                                           "num_evals": 80})
  ok = write_thresholds(tmp_path / "ok.toml", _ENTRY.format(bound=350))  # 400 at 100 k
  assert check.check_main([str(root), "--thresholds", ok]) == 0
  make_run(root, "c", seed=2, algo_config={**base, "actor_preactivation_penalty": 0.01})
  assert check.check_main([str(root), "--thresholds", ok]) == 2
  captured = capsys.readouterr()
  assert "MISSING" in captured.out
  assert ("runs of one variant disagree on actor_preactivation_penalty: 0.0 in b, 0.01 in c"
          in captured.err)


def test_check_rejects_bad_entries(runs_root, tmp_path, capsys):
  path = write_thresholds(tmp_path / "x.toml", _ENTRY.format(bound=1).replace("min", "up"))
  assert check.check_main([str(runs_root), "--thresholds", path]) == 2
  assert "direction 'up'" in capsys.readouterr().err


def test_repo_thresholds_name_cells_of_shipped_specs():
  """Every bound in thresholds.toml names a benchmark whose sweep spec has that task and
  variant, so no bound can silently match no runs; CI's bench-quick has bounds."""
  import tomllib
  repo = pathlib.Path(__file__).resolve().parents[1]
  t = check.load_thresholds(repo / "thresholds.toml")
  specs = {}
  for path in (repo / "sweeps").glob("*.toml"):
    spec = tomllib.loads(path.read_text())
    specs[spec["sweep"]["name"]] = spec
  for entry in t["cpu"] + t["gpu"]:
    spec = specs[entry["benchmark"]]
    assert entry["task"] in spec["sweep"]["tasks"], entry
    assert entry["variant"] in {v["name"] for v in spec["variant"]}, entry
  assert {e["variant"] for e in t["cpu"] if e["benchmark"] == "quick"} == {"d4pg", "ppo"}


def test_reports_never_import_algorithms():
  code = ("import sys, reports.report, reports.check; "
          "bad = [m for m in sys.modules if m.split('.')[0] in ('algorithms', 'jax')]; "
          "assert not bad, bad")
  subprocess.run([sys.executable, "-c", code], check=True,
                 cwd=pathlib.Path(__file__).resolve().parents[1])
