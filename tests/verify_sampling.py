#!/usr/bin/python3
"""Receivers are sampled on simulated time: after self-splitting shortens the DEM's step, the
samples of receivers.h5 stay evenly spaced at Output/Receiver interval (interpolated between the
steps around each sample time), and receivers.csv's dominant frequency uses that spacing.
Scene: the paper's 2 kg self-splitting charge to 0.6 ms (the step falls as blocks split),
receivers on the surface, sampled every 2e-6 s.
Checks: the split happened and the step fell; the sample times are t0 + k 2e-6 to 1e-12 s;
the dominant frequency of receivers.csv equals an FFT of receivers.h5 at that spacing.
usage: verify_sampling.py BIN SOURCE WORK"""
import csv, json, os, subprocess, sys

import h5py
import numpy as np

binary, source, work = sys.argv[1:4]
out = os.path.join(work, "sampling_after_split")
stations = os.path.join(work, "sampling.stations")
open(stations, "w").write("s1 11.1 10.1 7.9\ns2 12.1 10.1 7.9\ns3 14.1 10.1 7.9\n")
subprocess.run([binary, "run", os.path.join(source, "inputs/paper/particle_motion_2kg_self_splitting.prm"),
                "--output", out, "--set", "Output/Progress interval=0", "--set", "End time=0.0006",
                "--set", "Output/Write snapshots=false", "--set", "Output/Stations file=" + stations,
                "--set", "Output/Receiver interval=2e-6"], check=True, stdout=subprocess.DEVNULL)
s = json.load(open(os.path.join(out, "summary.json")))
with h5py.File(os.path.join(out, "receivers.h5")) as f:
    t, v = f["/time"][:], f["/velocity"][:]
ok = True
split = s["n_block_splits"] > 0 and s["dt_dem_s"] < s["dt_dem_critical_s"]
print("splits %d, final DEM step %.4g s" % (s["n_block_splits"], s["dt_dem_s"]))
ok &= split
dev = float(np.max(np.abs(t - (t[0] + 2e-6 * np.arange(len(t))))))
print("sample times against t0 + k 2e-6 s: max deviation %.3g s (< 1e-12) %s" % (dev, "ok" if dev < 1e-12 else "FAILED"))
ok &= dev < 1e-12
for r, row in enumerate(csv.DictReader(open(os.path.join(out, "receivers.csv")))):
    comp = int(np.argmax(np.max(np.abs(v[r]), axis=0)))
    sig = v[r, :, comp]
    n = 1
    while n < 4 * len(sig):
        n *= 2
    w = 0.5 * (1 - np.cos(2 * np.pi * np.arange(len(sig)) / (len(sig) - 1)))
    spec = np.abs(np.fft.rfft(w * sig, n))
    f_ref = (1 + int(np.argmax(spec[1:n // 2]))) / (n * 2e-6)
    got = float(row["dominant_frequency_hz"])
    good = abs(got - f_ref) <= 1e-6 * f_ref
    ok &= good
    print("%s: dominant frequency %.6g Hz, from receivers.h5 %.6g Hz %s" % (row["name"], got, f_ref, "ok" if good else "FAILED"))
sys.exit(0 if ok else 1)
