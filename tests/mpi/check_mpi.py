#!/usr/bin/python3
"""Checks of `sabat ensemble` under MPI (the tests of the MPI build).

  check_mpi.py same    --sabat BIN --np R [--reference BIN] -- ENSEMBLE ARGS...
      the single-process run (BIN started without a launcher, or --reference)
      and `mpirun -np R BIN ensemble ...` write the same file bitwise
      (compare_h5.py) and the same summary statistics
  check_mpi.py same-window --sabat BIN --np R [--reference BIN] -- WINDOW ARGS...
      the same for `sabat window`: the HDF5 file bitwise, the CSV table byte
      for byte
  check_mpi.py bad-file     --sabat BIN --np R
      an ensemble file with an error: exit 2 from mpirun, the error printed
      once (by rank 0), no output file
  check_mpi.py rank-failure --sabat BIN --np R
      one rank fails outside its members: exit 1, the message names the rank
      and its members, no output file and no partial file

mpirun: --mpiexec (default mpirun) with --mpiexec-flag (repeatable; default
--allow-run-as-root --oversubscribe, for OpenMPI as root on few cores);
--mpi-arg adds a sabat argument to the MPI run only (test hooks).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
LAUNCHER_VARS = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMI_RANK", "PMIX_RANK")


def plain_env():
    """The environment without the variables that mark an MPI launch."""
    return {k: v for k, v in os.environ.items() if k not in LAUNCHER_VARS}


def mpirun(args, np, cmd, **kw):
    line = [args.mpiexec, *args.mpiexec_flag, "-np", str(np), *cmd]
    print("$", " ".join(line), flush=True)
    return subprocess.run(line, capture_output=True, text=True, **kw)


def show(p):
    sys.stdout.write(p.stdout[-4000:])
    sys.stdout.write(p.stderr[-4000:])


def summary_stats(path):
    """The summary JSON without what depends on how the run was spread."""
    j = json.load(open(path))
    for k in ("wall_s", "threads", "mpi_ranks", "ranks"):
        j.pop(k, None)
    return j


def same(args, rest):
    if not rest:
        sys.exit("check_mpi.py same: the ensemble arguments are missing (after --)")
    with tempfile.TemporaryDirectory() as tmp:
        ref_h5, ref_js = os.path.join(tmp, "single.h5"), os.path.join(tmp, "single.json")
        mpi_h5, mpi_js = os.path.join(tmp, "mpi.h5"), os.path.join(tmp, "mpi.json")
        ref_bin = args.reference or args.sabat
        cmd = [ref_bin, "ensemble", *rest, "--quiet", "-o", ref_h5, "--summary-json", ref_js]
        print("$", " ".join(cmd), flush=True)
        p = subprocess.run(cmd, capture_output=True, text=True, env=plain_env())
        if p.returncode != 0:
            show(p)
            sys.exit(f"single-process run failed (exit {p.returncode})")
        p = mpirun(args, args.np, [args.sabat, "ensemble", *rest, *args.mpi_arg, "-o", mpi_h5,
                                   "--summary-json", mpi_js])
        show(p)
        if p.returncode != 0:
            sys.exit(f"mpirun -np {args.np} failed (exit {p.returncode})")
        ranks = json.load(open(mpi_js)).get("mpi_ranks")
        if ranks != args.np:
            sys.exit(f"the MPI run reports {ranks} ranks, not {args.np}: not the distributed path")
        import compare_h5
        ignore = []
        if os.path.realpath(ref_bin) != os.path.realpath(args.sabat):
            ignore = ["git_describe"]  # two builds may describe the tree differently
        sys.argv = ["compare_h5.py", ref_h5, mpi_h5, *sum((["--ignore-attr", a] for a in ignore), [])]
        if compare_h5.main() != 0:
            sys.exit(1)
        if summary_stats(ref_js) != summary_stats(mpi_js):
            sys.exit("the summary JSON statistics differ")
        print("summary JSON: same statistics (wall_s, threads, mpi_ranks, ranks excluded)")


def same_window(args, rest):
    if not rest:
        sys.exit("check_mpi.py same-window: the window arguments are missing (after --)")
    with tempfile.TemporaryDirectory() as tmp:
        files = {t: (os.path.join(tmp, t + ".h5"), os.path.join(tmp, t + ".csv"))
                 for t in ("single", "mpi")}
        ref_bin = args.reference or args.sabat
        h5, csv = files["single"]
        cmd = [ref_bin, "window", *rest, "--quiet", "-o", h5, "--csv", csv]
        print("$", " ".join(cmd), flush=True)
        p = subprocess.run(cmd, capture_output=True, text=True, env=plain_env())
        if p.returncode != 0:
            show(p)
            sys.exit(f"single-process run failed (exit {p.returncode})")
        h5, csv = files["mpi"]
        p = mpirun(args, args.np, [args.sabat, "window", *rest, *args.mpi_arg, "--quiet", "-o", h5,
                                   "--csv", csv])
        show(p)
        if p.returncode != 0:
            sys.exit(f"mpirun -np {args.np} failed (exit {p.returncode})")
        import compare_h5
        ignore = []
        if os.path.realpath(ref_bin) != os.path.realpath(args.sabat):
            ignore = ["git_describe"]
        sys.argv = ["compare_h5.py", files["single"][0], h5,
                    *sum((["--ignore-attr", a] for a in ignore), [])]
        if compare_h5.main() != 0:
            sys.exit(1)
        if open(files["single"][1], "rb").read() != open(csv, "rb").read():
            sys.exit("the CSV tables differ")
        print("CSV table: identical")


def bad_file(args):
    with tempfile.TemporaryDirectory() as tmp:
        bad = os.path.join(tmp, "bad.toml")
        with open(bad, "w") as f:
            f.write('name = "bad"\nmembers = 4\nseed = 1\nduration_s = 600.0\n'
                    'flight = "%s/ensembles/isa-per-axis.toml"\n'
                    '[soundings]\nfolder = "%s/soundings/ny-alesund"\n'
                    '[[uncertain]]\nname = "drag.K_CD"\ndistribution = "normal"\n'
                    'mean = 19.8\nsigma = -1.2\n' % (args.source, args.source))
        out = os.path.join(tmp, "bad.h5")
        p = mpirun(args, args.np, [args.sabat, "ensemble", bad, "-o", out], cwd=tmp)
        show(p)
        errors = [l for l in p.stderr.splitlines() if l.startswith("sabat: error:")]
        if p.returncode != 2:
            sys.exit(f"exit {p.returncode}, expected 2")
        if len(errors) != 1 or "sigma" not in errors[0]:
            sys.exit(f"expected the error once, naming sigma; got {errors}")
        left = os.listdir(tmp)
        if left != ["bad.toml"]:
            sys.exit(f"files left behind: {left}")
        print("bad file: exit 2, one error line, no output")


def rank_failure(args):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "fail.h5")
        ens = os.path.join(args.source, "ensembles", "ny-alesund-december.toml")
        fail = args.np - 1
        p = mpirun(args, args.np, [args.sabat, "ensemble", ens, "--members", "8", "-o", out,
                                   "--test-fail-rank", str(fail)], cwd=tmp)
        show(p)
        if p.returncode != 1:
            sys.exit(f"exit {p.returncode}, expected 1")
        want = f"sabat: run failed: rank {fail} (members "
        if want not in p.stderr:
            sys.exit(f"no line '{want}...' in stderr")
        left = os.listdir(tmp)
        if left:
            sys.exit(f"files left behind: {left}")
        print(f"rank {fail} failure: exit 1, reported with its members, no output")


def main():
    argv = sys.argv[1:]
    rest = []
    if "--" in argv:
        i = argv.index("--")
        argv, rest = argv[:i], argv[i + 1:]
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("check", choices=["same", "same-window", "bad-file", "rank-failure"])
    ap.add_argument("--sabat", required=True)
    ap.add_argument("--reference", help="single-process binary (default: --sabat)")
    ap.add_argument("--np", type=int, required=True)
    ap.add_argument("--mpiexec", default="mpirun")
    ap.add_argument("--mpi-arg", action="append", default=[],
                    help="extra sabat argument for the MPI run only (repeatable)")
    ap.add_argument("--mpiexec-flag", action="append")
    ap.add_argument("--source", default=os.path.dirname(os.path.dirname(HERE)))
    args = ap.parse_args(argv)
    if args.mpiexec_flag is None:
        args.mpiexec_flag = ["--allow-run-as-root", "--oversubscribe"]
    if args.check == "same":
        same(args, rest)
    elif args.check == "same-window":
        same_window(args, rest)
    elif args.check == "bad-file":
        bad_file(args)
    else:
        rank_failure(args)


if __name__ == "__main__":
    main()
