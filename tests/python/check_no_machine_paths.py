"""Files a validation study made hold no path of the machine they were made on.

usage: check_no_machine_paths.py DIR...

Every file under each DIR (the ensembles, their checkpoints, the JSON and CSV
written from them) is searched for the folder's absolute path and for the
folder two levels above it (the build's tests folder, which holds every
smoke study's folders), and every jamode file's command_line header must read
`jamode ...`: the studies run jamode inside their work folder with relative
file names, so that their committed files say nothing about where they ran.
"""
import os
import sys

import h5py


def main(dirs):
    bad = []
    checked = 0
    for top in dirs:
        top = os.path.abspath(top)
        marks = {top.encode(), os.path.dirname(os.path.dirname(top)).encode()}
        for root, _, files in os.walk(top):
            for name in files:
                path = os.path.join(root, name)
                with open(path, "rb") as f:
                    data = f.read()
                checked += 1
                for mark in marks:
                    if mark in data:
                        bad.append(f"{path}: holds {mark.decode()}")
                if name.endswith(".h5"):
                    with h5py.File(path, "r") as h:
                        line = h.attrs.get("command_line", b"")
                        line = line.decode() if isinstance(line, bytes) else str(line)
                    if not line.startswith("jamode "):
                        bad.append(f"{path}: command_line is {line!r}")
    if checked == 0:
        bad.append("no file found under " + " ".join(dirs))
    for b in bad:
        print(b)
    print(f"{checked} files checked, {len(bad)} problems")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
