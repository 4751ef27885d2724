"""SAC binary files (little-endian, header version 6), one per receiver component.
Header: 70 floats (words 0-69), 40 ints (words 70-109: 15 N-type, 20 enumerated, 5 logical),
then 24 character fields of 8 bytes with KEVNM 16 bytes (bytes 440-631); the samples follow as
NPTS floats. Undefined header values are -12345 (-12345.0, '-12345  ').
Samples are velocity in nm/s (the SAC convention for IDEP = IVEL). The receiver's Cartesian
position in m is in USER0-2 (STEL = z too), the first charge's in USER3-5; DIST is the distance
to the charge in km (SAC's unit); LCALDA = 0 so no reader recomputes it from STLA/STLO."""
import struct

import numpy as np

UNDEF_F = -12345.0
UNDEF_I = -12345
UNDEF_K = b"-12345  "

# Float header words.
F = {"DELTA": 0, "DEPMIN": 1, "DEPMAX": 2, "B": 5, "E": 6, "O": 7, "STLA": 31, "STLO": 32,
     "STEL": 33, "STDP": 34, "EVLA": 35, "EVLO": 36, "EVEL": 37, "EVDP": 38, "USER0": 40,
     "USER1": 41, "USER2": 42, "USER3": 43, "USER4": 44, "USER5": 45, "DIST": 50, "DEPMEN": 56,
     "CMPAZ": 57, "CMPINC": 58}
# Integer header words (0-based, counted from the start of the header).
I = {"NZYEAR": 70, "NZJDAY": 71, "NZHOUR": 72, "NZMIN": 73, "NZSEC": 74, "NZMSEC": 75,
     "NVHDR": 76, "NPTS": 79, "IFTYPE": 85, "IDEP": 86, "IZTYPE": 87, "LEVEN": 105,
     "LPSPOL": 106, "LOVROK": 107, "LCALDA": 108}
# Character header: (byte offset, length).
K = {"KSTNM": (440, 8), "KEVNM": (448, 16), "KUSER0": (576, 8), "KCMPNM": (600, 8),
     "KNETWK": (608, 8)}
ITIME, IVEL, IO = 1, 7, 11
# Component orientation, x east, y north, z up: (CMPAZ, CMPINC) in degrees.
ORIENTATION = {"x": (90.0, 90.0), "y": (0.0, 90.0), "z": (0.0, 0.0)}


def _text(s, n):
    b = s.encode("ascii", "replace")[:n]
    return b + b" " * (n - len(b))


def sac_bytes(samples, delta, b, station, component, position, charge=None, distance_m=None,
              event=""):
    """The bytes of one SAC file. samples in the file's unit (nm/s here), float32 on disk."""
    data = np.asarray(samples, dtype="<f4")
    fl = np.full(70, UNDEF_F, dtype="<f4")
    it = np.full(40, UNDEF_I, dtype="<i4")
    fl[F["DELTA"]] = delta
    fl[F["B"]] = b
    fl[F["E"]] = np.float32(b) + np.float32(delta) * (len(data) - 1)
    fl[F["O"]] = 0.0
    fl[F["DEPMIN"]] = data.min()
    fl[F["DEPMAX"]] = data.max()
    fl[F["DEPMEN"]] = data.astype(float).mean()
    for k in range(3):
        fl[F["USER%d" % k]] = position[k]
    fl[F["STEL"]] = position[2]
    if charge is not None:
        for k in range(3):
            fl[F["USER%d" % (3 + k)]] = charge[k]
    if distance_m is not None:
        fl[F["DIST"]] = distance_m / 1000.0
    fl[F["CMPAZ"]], fl[F["CMPINC"]] = ORIENTATION[component]

    def seti(name, value):
        it[I[name] - 70] = value
    seti("NVHDR", 6)
    seti("NPTS", len(data))
    seti("IFTYPE", ITIME)
    seti("IDEP", IVEL)
    seti("IZTYPE", IO)
    seti("LEVEN", 1)
    seti("LPSPOL", 1)
    seti("LOVROK", 1)
    seti("LCALDA", 0)
    chars = bytearray(UNDEF_K * 24)  # 192 bytes; KEVNM's 16 are two undefined fields
    for name, value in (("KSTNM", station), ("KEVNM", event), ("KCMPNM", component.upper()),
                        ("KNETWK", "BF"), ("KUSER0", "nm/s")):
        off, n = K[name]
        chars[off - 440:off - 440 + n] = _text(value, n)
    return fl.tobytes() + it.tobytes() + bytes(chars) + data.tobytes()


def write_receiver(folder, name, t, v, position, charge=None, distance_m=None, event=""):
    """Three files NAME.X.sac, NAME.Y.sac, NAME.Z.sac; v in m/s (T x 3). Returns their names."""
    delta = float(t[1] - t[0])
    files = []
    for c, comp in enumerate("xyz"):
        fname = "%s.%s.sac" % (name, comp.upper())
        with open("%s/%s" % (folder, fname), "wb") as f:
            f.write(sac_bytes(v[:, c] * 1e9, delta, float(t[0]), name, comp, position, charge,
                              distance_m, event))
        files.append(fname)
    return files


assert struct.calcsize("<70f40i192s") == 632
