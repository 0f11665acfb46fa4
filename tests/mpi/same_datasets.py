#!/usr/bin/python3
"""Every dataset of results.h5, bit for bit: the MPI tests' comparison of runs with the reference run.

    /usr/bin/python3 tests/mpi/same_datasets.py REFERENCE_FOLDER FOLDER [FOLDER ...]

Exits 1 naming the first folder whose results.h5 holds other datasets, or a dataset whose dtype, shape or bytes
differ from the reference's; prints the count of datasets compared otherwise. One Python for all folders: its start
costs 0.2 s.
"""

import sys

import h5py


def datasets(f):
    names = []
    f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
    return names


def main(ref_dir, dirs):
    with h5py.File(f"{ref_dir}/results.h5", "r") as ref:
        names = datasets(ref)
        for d in dirs:
            with h5py.File(f"{d}/results.h5", "r") as got:
                if datasets(got) != names:
                    sys.exit(f"FAIL: {d}: results.h5 holds other datasets than {ref_dir}'s")
                for n in names:
                    a, b = ref[n][()], got[n][()]
                    if a.dtype != b.dtype or a.shape != b.shape or a.tobytes() != b.tobytes():
                        sys.exit(f"FAIL: {d}: results.h5 /{n} differs from {ref_dir}'s")
    print(f"results.h5: {len(names)} datasets bit-identical in {len(dirs)} run(s)")


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2:])
