"""JAX's persistent compilation cache, carried from one device machine to the next.

A device machine starts bare every session, so each session compiled again what the last one
had: of session 58's 1 278 s of calls, ~60 % went to compiles (D4PG 187 s, our PPO 167 s,
Brax SAC 65 s, two Brax PPO runs cut at 186 s inside theirs). JAX keys a cached program by
the program with its debug information stripped, the device kind, the platform's version,
the XLA flags and the compile options (``jax._src.cache_key``): nothing of the machine
itself, so on the same kind of card and the same jaxlib a program cached by one machine loads
on another, from a cache at the same path (the compile options name XLA's own caches inside
it): ``campaign.sh``'s default, ``$HOME/.cache/d4pg-bench/xla``, is root's on every device
machine.

``campaign.sh`` packs its cache into ``OUT/xla-CARD.tgz`` when a part ends, newest entries
first and within what a call may bring back (16 MiB a file); a later call that carries
``.device/xla/`` seeds its cache from every archive there::

  python -m benchmarks.xla_cache pack CACHE_DIR OUT.tgz [--max-mib 15]
  python -m benchmarks.xla_cache seed CACHE_DIR ARCHIVE.tgz...

Neither ever fails a part: a cache that cannot be packed or an archive that cannot be read
is reported in one line and left out, and the programs compile as they would without it.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import pathlib
import sys
import tarfile

MAX_MIB = 15.0
"""The largest archive ``pack`` writes: under the device's 16 MiB a returned file, with room
for the gzip stream's own overhead."""


@dataclasses.dataclass(frozen=True)
class Packed:
  """What ``pack`` put into its archive."""
  entries: int
  """Files packed, the newest of the cache."""
  of_entries: int
  """Files in the cache."""
  raw_bytes: int
  """Their size before compression."""
  archive_bytes: int
  """The archive's size (0: none written)."""


def _entries(cache: pathlib.Path) -> list[pathlib.Path]:
  """The cache's files, newest first: the programs of the parts just run lead."""
  files = [p for p in cache.rglob("*") if p.is_file() and not p.is_symlink()]
  return sorted(files, key=lambda p: p.stat().st_mtime, reverse=True)


def _archive(cache: pathlib.Path, files: list[pathlib.Path], path: pathlib.Path) -> int:
  """Writes ``files`` (relative to ``cache``) as a gzipped tar at ``path``; returns its size."""
  with tarfile.open(path, "w:gz") as tar:
    for f in files:
      tar.add(f, arcname=str(f.relative_to(cache)), recursive=False)
  return path.stat().st_size


def pack(cache: pathlib.Path, out: pathlib.Path, max_mib: float = MAX_MIB) -> Packed:
  """Packs the newest entries of ``cache`` into ``out``, at most ``max_mib`` MiB compressed.

  Takes the newest files up to four times the limit before compression, then shrinks that
  budget by the ratio the archive compressed at until it fits; writes nothing where not even
  the newest file fits.

  >>> pack(pathlib.Path("~/.cache/d4pg-bench/xla").expanduser(), pathlib.Path("xla.tgz"))
  Packed(entries=12, of_entries=12, raw_bytes=..., archive_bytes=...)
  """
  if max_mib <= 0:
    raise ValueError(f"max_mib must be > 0, got {max_mib}")
  files = _entries(cache) if cache.is_dir() else []
  limit = int(max_mib * 2**20)
  budget = 4 * limit
  # Through a temporary name: a pack cut off mid-write, or one too large, never replaces a
  # whole one already there.
  tmp = out.with_name(f".{out.name}.{os.getpid()}")
  while files:
    chosen, raw = [], 0
    for f in files:
      size = f.stat().st_size
      if raw + size > budget:
        break
      chosen.append(f)
      raw += size
    if not chosen:
      break
    archived = _archive(cache, chosen, tmp)
    if archived <= limit:
      tmp.replace(out)
      return Packed(len(chosen), len(files), raw, archived)
    tmp.unlink()
    budget = int(raw * limit / archived * 0.95)  # at the ratio it compressed at, with room
  return Packed(0, len(files), 0, 0)


def _safe(member: tarfile.TarInfo) -> bool:
  """A regular file inside the cache: no absolute path, no ``..``, no links or devices."""
  parts = pathlib.PurePosixPath(member.name).parts
  return member.isfile() and not member.name.startswith("/") and ".." not in parts


def seed(cache: pathlib.Path, archives: list[pathlib.Path]) -> int:
  """Extracts every archive's entries into ``cache``, keeping entries already there; returns
  how many it added. An archive that cannot be read is reported and skipped."""
  cache.mkdir(parents=True, exist_ok=True)
  added = 0
  for archive in archives:
    try:
      with tarfile.open(archive, "r:gz") as tar:
        for member in tar:
          if not _safe(member) or (cache / member.name).exists():
            continue
          tar.extract(member, cache, filter="data")
          added += 1
    except (OSError, tarfile.TarError, EOFError) as e:
      print(f"xla_cache: skipped {archive} ({e})", file=sys.stderr)
  return added


def main(argv: list[str] | None = None) -> int:
  parser = argparse.ArgumentParser(prog="python -m benchmarks.xla_cache", description=__doc__,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
  sub = parser.add_subparsers(dest="command", required=True)
  p = sub.add_parser("pack", help="the cache's newest entries into one archive")
  p.add_argument("cache", type=pathlib.Path)
  p.add_argument("out", type=pathlib.Path)
  p.add_argument("--max-mib", type=float, default=MAX_MIB)
  s = sub.add_parser("seed", help="a cache from archives that earlier calls packed")
  s.add_argument("cache", type=pathlib.Path)
  s.add_argument("archives", type=pathlib.Path, nargs="+")
  args = parser.parse_args(argv)
  if args.command == "pack":
    try:
      done = pack(args.cache, args.out, args.max_mib)
    except ValueError as e:
      parser.error(str(e))
    print(f"xla_cache: packed {done.entries} of {done.of_entries} entries "
          f"({done.raw_bytes / 2**20:.1f} MiB) into {args.out} "
          f"({done.archive_bytes / 2**20:.1f} MiB)" if done.entries else
          f"xla_cache: nothing packed ({done.of_entries} entries; none fits {args.max_mib} MiB)")
  else:
    print(f"xla_cache: seeded {args.cache} with {seed(args.cache, args.archives)} entries")
  return 0


if __name__ == "__main__":
  sys.exit(main())
