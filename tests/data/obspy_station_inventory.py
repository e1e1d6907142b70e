"""A station's metadata as a network publishes it, written by ObsPy, for
tests/obspy_stationxml.rs: XX.BRG1 with an accelerometer under location ""
in two epochs (recalibrated on 2020-01-01), a second accelerometer under
location "2C" from 2018-01-01, and a broadband seismometer (HH?, in m/s)
under "00"; and a miniSEED record of the "2C" accelerometer in counts.

Usage: python obspy_station_inventory.py OUT_DIR
Prints a JSON line: the files and the sensitivities written.
"""
import json
import sys

import numpy as np
from obspy import Stream, Trace, UTCDateTime
from obspy.core.inventory import (Channel, InstrumentSensitivity, Inventory,
                                  Network, Response, Site, Station)

out = sys.argv[1]
SENS = {"old": 400000.0, "new": 419430.4, "2c": 213000.0, "hh": 1.5e9}


def channel(code, loc, sensitivity, units, start, end=None):
    azimuth, dip = {"N": (0.0, 0.0), "E": (90.0, 0.0), "Z": (0.0, -90.0)}[code[-1]]
    c = Channel(code=code, location_code=loc, latitude=35.0, longitude=139.0,
                elevation=10.0, depth=0.0, azimuth=azimuth, dip=dip,
                sample_rate=100.0, start_date=UTCDateTime(start),
                end_date=UTCDateTime(end) if end else None)
    c.response = Response(instrument_sensitivity=InstrumentSensitivity(
        value=sensitivity, frequency=1.0, input_units=units,
        output_units="COUNTS"))
    return c


channels = []
for o in "NEZ":
    channels.append(channel("HN" + o, "", SENS["old"], "M/S**2", "2015-01-01", "2020-01-01"))
    channels.append(channel("HN" + o, "", SENS["new"], "M/S**2", "2020-01-01"))
    channels.append(channel("HN" + o, "2C", SENS["2c"], "M/S**2", "2018-01-01"))
    channels.append(channel("HH" + o, "00", SENS["hh"], "M/S", "2015-01-01"))
station = Station(code="BRG1", latitude=35.0, longitude=139.0, elevation=10.0,
                  site=Site(name="bridge pier 1"), channels=channels,
                  start_date=UTCDateTime("2015-01-01"))
inventory = Inventory(networks=[Network(code="XX", stations=[station])],
                      source="railquake test")
xml = f"{out}/inventory.xml"
inventory.write(xml, format="STATIONXML")

# Two seconds of the "2C" accelerometer: N, E, Z counts of known ramps.
start = UTCDateTime("2024-06-01T00:00:00")
traces = []
for k, o in enumerate("NEZ"):
    data = (np.arange(200, dtype=np.int32) * (k + 1) - 100 * (k + 1)).astype(np.int32)
    traces.append(Trace(data=data, header={
        "network": "XX", "station": "BRG1", "location": "2C",
        "channel": "HN" + o, "sampling_rate": 100.0, "starttime": start}))
mseed = f"{out}/brg1-2c.mseed"
Stream(traces).write(mseed, format="MSEED", encoding="STEIM2", reclen=512)
print(json.dumps({"xml": xml, "mseed": mseed, "sensitivity": SENS,
                  "start": start.timestamp}))
