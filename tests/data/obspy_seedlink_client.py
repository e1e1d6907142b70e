"""ObsPy's SeedLink client against a SeedLink server (tests/obspy_seedlink.rs):
INFO ID and CAPABILITIES, then one station's channels in multi-station mode
until N records have arrived. Prints one JSON object."""
import json
import sys

from obspy.clients.seedlink.easyseedlink import EasySeedLinkClient

address, network, station, selector, wanted = sys.argv[1:6]
wanted = int(wanted)


class Enough(Exception):
    pass


class Collector(EasySeedLinkClient):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.traces = []

    def on_data(self, trace):
        self.traces.append(trace)
        if len(self.traces) >= wanted:
            raise Enough()


client = Collector(address, autoconnect=False)
# SeedLinkConnection's socket time-out is None by default, which its own
# connect() cannot compare: give it one.
client.conn.timeout = 10.0
client.connect()
info_id = client.get_info("ID")
capabilities = client.capabilities
client.select_stream(network, station, selector)
try:
    client.run()
except Enough:
    pass
print(json.dumps({
    "id": info_id,
    "capabilities": capabilities,
    "traces": [
        {
            "id": t.id,
            "start": t.stats.starttime.timestamp,
            "rate": t.stats.sampling_rate,
            "data": [int(v) for v in t.data],
        }
        for t in client.traces
    ],
}))
