"""`voxmocap devices`: the depth devices OpenNI2 sees (URI, vendor, name, serial)."""

from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    p = sub.add_parser("devices", help="list the devices OpenNI2 sees", description=__doc__)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from voxmocap.capture.sources import list_devices

    devices = list_devices()
    if not devices:
        print("OpenNI2 sees no device: plug in a sensor (and check its USB permissions), or point "
              "VOXMOCAP_SIMXTION_CONFIG at a simulated Xtion configuration")
        return 0
    rows = [("URI", "VENDOR", "NAME", "SERIAL")] + [(d.uri, d.vendor, d.name, d.serial or "-") for d in devices]
    widths = [max(len(r[c]) for r in rows) for c in range(3)]
    for r in rows:
        print("  ".join(v.ljust(w) for v, w in zip(r[:3], widths)) + "  " + r[3])
    return 0
