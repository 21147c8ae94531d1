"""benchmarks/xla_cache.py: JAX's compilation cache packed on one machine, seeded on the next."""

from __future__ import annotations

import io
import os
import pathlib
import shutil
import subprocess
import sys
import tarfile

import pytest

from benchmarks import xla_cache

ROOT = pathlib.Path(__file__).parent.parent


def _cache(tmp_path: pathlib.Path, sizes: dict[str, int]) -> pathlib.Path:
  """A cache of files named as given, each of that many random (incompressible) bytes, the
  first the newest."""
  cache = tmp_path / "cache"
  cache.mkdir()
  for age, (name, size) in enumerate(sizes.items()):
    path = cache / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(os.urandom(size))
    os.utime(path, (1e9 - age, 1e9 - age))
  return cache


def test_pack_takes_the_newest_entries_that_fit(tmp_path):
  mib = 2**20
  cache = _cache(tmp_path, {"new": mib, "sub/middle": mib, "old": mib})
  out = tmp_path / "xla.tgz"
  packed = xla_cache.pack(cache, out, max_mib=2.5)  # random bytes do not compress
  assert (packed.entries, packed.of_entries, packed.raw_bytes) == (2, 3, 2 * mib)
  assert packed.archive_bytes == out.stat().st_size <= 2.5 * mib
  with tarfile.open(out) as tar:
    assert sorted(tar.getnames()) == ["new", "sub/middle"]


def test_pack_writes_nothing_where_not_even_the_newest_entry_fits(tmp_path):
  cache = _cache(tmp_path, {"big": 2**20})
  out = tmp_path / "xla.tgz"
  assert xla_cache.pack(cache, out, max_mib=0.5) == xla_cache.Packed(0, 1, 0, 0)
  assert not out.exists() and not list(tmp_path.glob(".xla.tgz.*"))
  out.write_bytes(b"an earlier part's archive")  # ... and leaves one already there alone
  xla_cache.pack(cache, out, max_mib=0.5)
  assert out.read_bytes() == b"an earlier part's archive"


def test_pack_of_a_missing_cache_writes_nothing(tmp_path):
  assert xla_cache.pack(tmp_path / "none", tmp_path / "xla.tgz").entries == 0
  assert not (tmp_path / "xla.tgz").exists()


def test_pack_refuses_an_impossible_limit(tmp_path):
  with pytest.raises(ValueError, match="max_mib must be > 0"):
    xla_cache.pack(tmp_path, tmp_path / "xla.tgz", max_mib=0)


def test_seed_adds_what_is_missing_and_keeps_what_is_there(tmp_path):
  packed = _cache(tmp_path, {"a": 10, "sub/b": 10})
  xla_cache.pack(packed, tmp_path / "xla.tgz")
  target = tmp_path / "target"
  target.mkdir()
  (target / "a").write_bytes(b"this machine's own")
  assert xla_cache.seed(target, [tmp_path / "xla.tgz"]) == 1
  assert (target / "a").read_bytes() == b"this machine's own"
  assert (target / "sub" / "b").read_bytes() == (packed / "sub" / "b").read_bytes()


def test_seed_skips_a_corrupt_archive_and_unsafe_members(tmp_path, capsys):
  corrupt = tmp_path / "corrupt.tgz"
  corrupt.write_bytes(b"not a gzip stream")
  unsafe = tmp_path / "unsafe.tgz"
  with tarfile.open(unsafe, "w:gz") as tar:
    for name in ("../outside", "/absolute", "fine"):
      info = tarfile.TarInfo(name)
      info.size = 4
      tar.addfile(info, io.BytesIO(b"data"))
    link = tarfile.TarInfo("link")
    link.type, link.linkname = tarfile.SYMTYPE, "/etc/passwd"
    tar.addfile(link)
  target = tmp_path / "target"
  assert xla_cache.seed(target, [corrupt, unsafe]) == 1
  assert [p.name for p in target.iterdir()] == ["fine"]
  assert not (tmp_path / "outside").exists()
  assert f"xla_cache: skipped {corrupt}" in capsys.readouterr().err


_COMPILE = """
import sys
import jax
jax.config.update("jax_compilation_cache_dir", sys.argv[1])
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0)
events = []
jax.monitoring.register_event_listener(lambda event, **kw: events.append(event))
jax.jit(lambda x: (x * 2.0).sum())(jax.numpy.ones(7)).block_until_ready()
count = lambda name: sum(e.endswith(name) for e in events)
print(count("/cache_hits"), count("/cache_misses"))
"""


def _hits_misses(cache: pathlib.Path) -> tuple[int, int]:
  """The cache's hits and misses in a fresh process that runs a jitted program (and the
  programs that make its input) with ``cache``."""
  done = subprocess.run([sys.executable, "-c", _COMPILE, str(cache)], capture_output=True,
                        text=True, timeout=120, env={**os.environ, "JAX_PLATFORMS": "cpu"})
  assert done.returncode == 0, done.stderr
  hits, misses = done.stdout.split()[-2:]
  return int(hits), int(misses)


def test_a_program_packed_from_one_cache_loads_from_another(tmp_path):
  """What carrying a cache to another machine relies on: programs that one process compiled
  into its cache, packed, and seeded into an empty cache at the same path (another machine's
  home), are hits for a fresh process there. At another path they would not be: JAX puts XLA's
  own caches under the cache's folder through the compile options, which are in the key."""
  cache = tmp_path / "home" / "xla"
  hits, compiled = _hits_misses(cache)  # an empty cache compiles, and keeps the programs
  assert hits == 0 and compiled >= 1
  assert xla_cache.pack(cache, tmp_path / "xla.tgz").entries == compiled
  shutil.rmtree(cache)
  assert xla_cache.seed(cache, [tmp_path / "xla.tgz"]) == compiled
  assert _hits_misses(cache) == (compiled, 0)


def test_the_command_line_says_what_it_did(tmp_path):
  cache = _cache(tmp_path, {"a": 100})
  run = lambda *args: subprocess.run([sys.executable, "-m", "benchmarks.xla_cache", *args],
                                     cwd=ROOT, capture_output=True, text=True, timeout=60)
  packed = run("pack", str(cache), str(tmp_path / "xla.tgz"))
  assert packed.returncode == 0 and "packed 1 of 1 entries" in packed.stdout
  seeded = run("seed", str(tmp_path / "new"), str(tmp_path / "xla.tgz"))
  assert seeded.returncode == 0 and "with 1 entries" in seeded.stdout
  refused = run("pack", str(cache), str(tmp_path / "x.tgz"), "--max-mib", "-1")
  assert refused.returncode == 2 and "max_mib must be > 0" in refused.stderr
