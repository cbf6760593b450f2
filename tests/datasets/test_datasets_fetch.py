"""Real data for every user: packaged copies, and bounded downloads from a local server here.

The UCI tables ship inside the package and are read with no data folder and no network. The
downloader (for files that are not shipped) is tested against a local HTTP server
(``http.server`` in a thread) that serves good files, wrong files, endless bodies, slow drips
and broken transfers; no test reaches the internet.
"""

import gzip
import hashlib
import http.client
import http.server
import os
import threading

import numpy as np
import pytest

from skautomata.datasets import (DataDownloadError, _fetch, fetch_file, get_data_home,
                                 load_carmen_log, load_occupancy, load_wall_following)
from skautomata.datasets._fetch import PACKAGED, REGISTRY, DataFile, packaged_copy
from skautomata.datasets._paths import shared_data_dir

SHARED = shared_data_dir()
needs_shared = pytest.mark.skipif(not all((SHARED / f).is_file() for f in PACKAGED),
                                  reason=f"offline copy of the real data not available: {SHARED}")

# recorded independently of the package: SHA-256 and size of the UCI files as published
KNOWN = {
    "occupancy/datatraining.txt":
        ("f761c315b11cfc7b04efb4401b5d4017830ce1efb73dbaf190e0a5d1c6aa2212", 540780),
    "occupancy/datatest.txt":
        ("3c99c3a9ad6e5de8d734ba1c3f2e0a7300832826478225f5a6a8519d7e3b5f07", 182971),
    "occupancy/datatest2.txt":
        ("e70f733dc980b26950d071227a66f68dc6ef54ee48ec7eb9f5ee62230daeab5f", 652011),
    "wall_following/sensor_readings_24.data":
        ("d16340156958f2317c63a93418ab9aa7d60ad0d07869c2e5854d6f14a0755317", 870516),
}
TEST_FILE = "occupancy/datatest.txt"


def _packaged_bytes(rel):
    return gzip.decompress(packaged_copy(rel).read_bytes())


class _Server:
    """Serve ``files`` (URL path -> bytes) on 127.0.0.1; ``behaviour`` (URL path -> name)
    replaces a file by a misbehaving answer. Records the requested paths."""

    def __init__(self, files, behaviour=None, interval=0.2):
        self.requests = []
        self.stop = threading.Event()
        server = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def do_GET(self):
                server.requests.append(self.path)
                how = (behaviour or {}).get(self.path)
                body = files.get(self.path)
                try:
                    if how is None and body is None:
                        self.send_error(404, "File not found")
                    elif how is None:
                        self._head(len(body))
                        self.wfile.write(body)
                    elif how == "endless":  # no Content-Length, never ends
                        self._head(None)
                        while not server.stop.is_set():
                            self.wfile.write(b"0" * 65536)
                    elif how == "announces_more":
                        self._head(10 * len(body))
                        self.wfile.write(body)
                    elif how == "drip":  # one byte per interval
                        self._head(len(body))
                        for byte in body:
                            if server.stop.wait(interval):
                                break
                            self.wfile.write(bytes([byte]))
                            self.wfile.flush()
                    elif how == "silent":  # accepts, never answers
                        server.stop.wait(60)
                    elif how == "drip_headers":  # an answer whose headers never end
                        self.wfile.write(b"HTTP/1.0 200 OK\r\nX-Slow: ")
                        while not server.stop.wait(interval):
                            self.wfile.write(b"x")
                            self.wfile.flush()
                    elif how == "breaks_off":  # announces the whole file, sends half
                        self._head(len(body))
                        self.wfile.write(body[:len(body) // 2])
                        self.wfile.flush()
                        self.close_connection = True
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client gave up, as it should

            def _head(self, length):
                self.send_response(200)
                if length is not None:
                    self.send_header("Content-Length", str(length))
                self.end_headers()

        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def close(self):
        self.stop.set()
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join()


@pytest.fixture
def files():
    """The packaged UCI files, uncompressed, by URL path (a test may corrupt its copy)."""
    return {f"/{rel}": _packaged_bytes(rel) for rel in PACKAGED}


@pytest.fixture
def serve(files):
    servers = []

    def start(behaviour=None, **kwargs):
        servers.append(_Server(files, behaviour, **kwargs))
        return servers[-1]
    yield start
    for s in servers:
        s.close()


@pytest.fixture
def home(tmp_path, monkeypatch):
    """An empty data home that does not exist yet."""
    folder = tmp_path / "home"
    monkeypatch.setenv("SKAUTOMATA_DATA", str(folder))
    return folder


def _left_in(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*")) \
        if folder.exists() else []


# -- the packaged copies ---------------------------------------------------------------------

@pytest.mark.parametrize("rel", sorted(KNOWN))
def test_packaged_copy_is_the_published_file_byte_for_byte(rel):
    raw = _packaged_bytes(rel)
    assert (hashlib.sha256(raw).hexdigest(), len(raw)) == KNOWN[rel]
    assert (REGISTRY[rel].sha256, REGISTRY[rel].size) == KNOWN[rel]
    assert packaged_copy(rel).stat().st_size < 0.3 * len(raw)  # compressed


def test_attribution_ships_beside_the_data():
    text = (packaged_copy(TEST_FILE).parent / "ATTRIBUTION.md").read_text()
    for needle in ("CC BY 4.0", "Freire", "Candanedo", "Feldheim", "UCI Machine Learning",
                   "2009", "2016"):
        assert needle in text
    assert "Candanedo" in load_occupancy.__doc__ and "CC BY 4.0" in load_occupancy.__doc__
    assert "Freire" in load_wall_following.__doc__ and "CC BY 4.0" in load_wall_following.__doc__


def test_carmen_logs_are_not_shipped():
    assert all(not rel.startswith("carmen/") for rel in PACKAGED)
    assert packaged_copy("carmen/intel-corrected.log.gz") is None
    data = packaged_copy(TEST_FILE).parent
    assert not [p.name for p in data.iterdir() if "carmen" in p.name or p.name.endswith(".log")]


def test_loaders_need_no_data_folder_and_no_network(home, monkeypatch, serve):
    server = serve()
    monkeypatch.setenv("SKAUTOMATA_DATA_URL", server.url)
    occupancy = load_occupancy(subset="all")
    wall = load_wall_following()
    assert occupancy.data.shape == (8143 + 2665 + 9752, 5)
    assert wall.data.shape == (5456, 24)
    assert server.requests == [] and not home.exists()
    # the same numbers as parsing the published files themselves
    for rel in PACKAGED:
        (home / rel).parent.mkdir(parents=True, exist_ok=True)
        (home / rel).write_bytes(_packaged_bytes(rel))
    np.testing.assert_array_equal(occupancy.data,
                                  load_occupancy(home / "occupancy", subset="all").data)
    np.testing.assert_array_equal(wall.data, load_wall_following(home / "wall_following").data)
    assert wall.target.tolist() == load_wall_following(home / "wall_following").target.tolist()


@needs_shared
def test_packaged_copies_equal_the_offline_copy():
    for rel in PACKAGED:
        assert _packaged_bytes(rel) == (SHARED / rel).read_bytes(), rel


@pytest.mark.parametrize("damage, match", [
    (lambda raw: gzip.compress(raw.replace(b"23.7", b"23.8", 1)), "damaged .*SHA-256"),
    (lambda raw: gzip.compress(raw)[:1000], "damaged"),
    (lambda raw: b"not gzip at all", "damaged"),
])
def test_a_damaged_packaged_copy_is_a_clear_error(tmp_path, monkeypatch, damage, match):
    data = tmp_path / "data"
    data.mkdir()
    (data / "occupancy_datatest.txt.gz").write_bytes(damage(_packaged_bytes(TEST_FILE)))
    monkeypatch.setattr(_fetch, "_PACKAGE_DATA", data)
    with pytest.raises(ValueError, match=match) as info:
        load_occupancy(subset="test")
    assert "occupancy_datatest.txt.gz" in str(info.value) and "reinstall" in str(info.value)


def test_without_a_packaged_copy_the_data_home_is_read(tmp_path, home, monkeypatch):
    (home / "occupancy").mkdir(parents=True)
    (home / TEST_FILE).write_bytes(_packaged_bytes(TEST_FILE))
    monkeypatch.setattr(_fetch, "_PACKAGE_DATA", tmp_path / "nothing")
    assert load_occupancy(subset="test").data.shape == (2665, 5)


# -- downloads -------------------------------------------------------------------------------

def test_a_missing_file_is_downloaded_checked_and_then_read_locally(home, serve, files):
    server = serve()
    for rel in PACKAGED:
        path = fetch_file(rel, base_url=server.url)
        assert path == home / rel and path.read_bytes() == files[f"/{rel}"]
    assert sorted(server.requests) == sorted(f"/{rel}" for rel in PACKAGED)
    assert _left_in(home) == sorted(["occupancy", "wall_following", *PACKAGED])
    fetch_file(TEST_FILE, base_url=server.url)  # second use: nothing downloaded again
    assert len(server.requests) == len(PACKAGED)


def _refused(match, **kwargs):
    with pytest.raises(DataDownloadError, match=match) as info:
        fetch_file(TEST_FILE, **kwargs)
    msg = str(info.value)
    assert len(msg.splitlines()) == 1 and "SKAUTOMATA_DATA_URL" in msg
    assert isinstance(info.value, ValueError)
    return msg


def test_a_file_that_does_not_match_its_checksum_is_refused_and_not_kept(home, serve, files,
                                                                          monkeypatch):
    files[f"/{TEST_FILE}"] = files[f"/{TEST_FILE}"].replace(b"23.7", b"23.8", 1)
    server = serve()
    monkeypatch.setenv("SKAUTOMATA_DATA_URL", server.url + "/")
    msg = _refused("does not match the checksum")
    assert f"{server.url}/{TEST_FILE}" in msg and REGISTRY[TEST_FILE].sha256 in msg
    assert not home.exists()


def test_unreachable_file_is_a_clear_error(home, serve, files):
    files.clear()  # every file is a 404
    server = serve()
    msg = _refused(f"cannot download {TEST_FILE} from {server.url}/{TEST_FILE}",
                   base_url=server.url)
    assert "404" in msg
    assert not home.exists()
    msg = _refused("Connection refused|URLError", base_url="http://127.0.0.1:9")
    assert not home.exists()
    with pytest.raises(ValueError, match="unknown data file"):
        fetch_file("nope/file.txt")
    with pytest.raises(ValueError, match="deadline must be a positive number"):
        fetch_file(TEST_FILE, deadline=0)


def test_an_endless_body_is_cut_at_the_known_size(home, serve):
    server = serve({f"/{TEST_FILE}": "endless"})
    msg = _refused(f"more than the file's {REGISTRY[TEST_FILE].size} bytes",
                   base_url=server.url)
    assert server.url in msg
    assert not home.exists()


def test_a_larger_content_length_is_refused_before_reading(home, serve, monkeypatch):
    server = serve({f"/{TEST_FILE}": "announces_more"})
    reads = []
    original = http.client.HTTPResponse.read1
    monkeypatch.setattr(http.client.HTTPResponse, "read1",
                        lambda self, n=-1: reads.append(n) or original(self, n))
    _refused(f"announces {10 * REGISTRY[TEST_FILE].size} bytes, more than the file's",
             base_url=server.url)
    assert reads == [] and not home.exists()


def test_a_slow_drip_is_abandoned_at_the_deadline(home, serve):
    server = serve({f"/{TEST_FILE}": "drip"}, interval=0.1)
    # every read returns well within the timeout: only the overall deadline stops it
    msg = _refused(r"not complete within the deadline of 1 s \(\d+ of 182971 bytes received\)",
                   base_url=server.url, timeout=30, deadline=1.0)
    assert server.url in msg
    assert not home.exists()


@pytest.mark.parametrize("how", ["silent", "drip_headers"])
def test_a_server_that_never_answers_is_abandoned_at_the_deadline(home, serve, how):
    # drip_headers: every read returns a byte long before the read timeout, and the headers
    # never end; only the deadline's watchdog stops it
    server = serve({f"/{TEST_FILE}": how}, interval=0.05)
    _refused("no answer within the deadline of 0.5 s", base_url=server.url, timeout=30,
             deadline=0.5)
    assert not home.exists()


def test_a_read_timeout_shorter_than_the_deadline_is_named_as_such(home, serve):
    server = serve({f"/{TEST_FILE}": "silent"})
    _refused("TimeoutError: timed out", base_url=server.url, timeout=0.3, deadline=30)
    assert not home.exists()


def test_a_transfer_that_breaks_off_leaves_nothing(home, serve):
    server = serve({f"/{TEST_FILE}": "breaks_off"})
    _refused(r"broke off after \d+ of 182971 bytes|body ended after \d+ of 182971",
             base_url=server.url)
    assert not home.exists()


def test_an_interruption_leaves_nothing_and_is_raised_as_is(home, serve, monkeypatch):
    """KeyboardInterrupt in the middle of the body (after a first chunk was written)."""
    server = serve()
    calls = []
    original = http.client.HTTPResponse.read1

    def read1(self, n=-1):
        calls.append(n)
        if len(calls) == 3:
            assert [p.name for p in (home / "occupancy").iterdir()][0].endswith(".part")
            raise KeyboardInterrupt
        return original(self, n)
    monkeypatch.setattr(http.client.HTTPResponse, "read1", read1)
    with pytest.raises(KeyboardInterrupt):
        fetch_file(TEST_FILE, base_url=server.url)
    assert len(calls) == 3 and not home.exists()


def test_a_folder_that_was_there_stays_and_keeps_its_files(home, serve, files):
    (home / "occupancy").mkdir(parents=True)
    (home / "occupancy" / "mine.txt").write_text("kept")
    files[f"/{TEST_FILE}"] = b"short"
    server = serve()
    _refused("body ended after 5 of 182971 bytes", base_url=server.url)
    assert _left_in(home) == ["occupancy", "occupancy/mine.txt"]


def test_the_offline_copy_is_never_written_into(tmp_path, monkeypatch):
    """The offline copy lacks a file: the download goes to the user cache, not into it."""
    offline, cache, calls = tmp_path / "offline", tmp_path / "cache", []
    offline.mkdir()
    monkeypatch.delenv("SKAUTOMATA_DATA", raising=False)
    monkeypatch.setattr(_fetch, "get_data_home", lambda data_home=None: offline)
    monkeypatch.setattr(_fetch, "shared_data_dir", lambda: offline)
    monkeypatch.setattr(_fetch, "user_cache_dir", lambda: cache)
    monkeypatch.setattr(_fetch, "_download", lambda rel, target, *args: calls.append(target))
    fetch_file("carmen/intel-corrected.log.gz")
    assert calls == [cache]


@needs_shared
def test_nothing_is_read_from_the_network_when_the_offline_copy_exists(monkeypatch, serve):
    server = serve()
    monkeypatch.delenv("SKAUTOMATA_DATA", raising=False)
    monkeypatch.setenv("SKAUTOMATA_DATA_URL", server.url)
    assert get_data_home() == SHARED  # the offline copy is the data home
    assert fetch_file(TEST_FILE) == SHARED / TEST_FILE
    assert server.requests == []


# -- the CARMEN logs: never shipped, from the data home or a mirror --------------------------

def test_a_carmen_log_without_a_mirror_says_where_to_put_it(home, monkeypatch):
    monkeypatch.delenv("SKAUTOMATA_DATA_URL", raising=False)
    with pytest.raises(DataDownloadError, match="no public download address") as info:
        load_carmen_log()
    assert str(home / "carmen" / "intel-corrected.log.gz") in str(info.value)
    assert not home.exists()


def test_a_carmen_log_is_downloaded_from_a_mirror(home, monkeypatch, serve, files):
    line = "FLASER 3 1.0 81.9 2.0 0 0 0 0 0 0 {t} host {t}\n"
    log = gzip.compress((line.format(t=0.0) + line.format(t=0.5)).encode(), mtime=0)
    rel = "carmen/intel-corrected.log.gz"
    monkeypatch.setitem(REGISTRY, rel, DataFile(hashlib.sha256(log).hexdigest(), None, len(log)))
    files[f"/{rel}"] = log
    server = serve()
    monkeypatch.setenv("SKAUTOMATA_DATA_URL", server.url)
    rec = load_carmen_log()
    assert rec.scans.tolist() == [[1.0, 2.0, 2.0], [1.0, 2.0, 2.0]]
    assert (home / rel).read_bytes() == log and server.requests == [f"/{rel}"]


def test_the_watchdog_stops_a_blocked_read_of_any_phase():
    """The deadline shuts the socket down: a blocked read returns although no byte comes."""
    import socket

    left, right = socket.socketpair()
    try:
        class Conn:
            sock = left
        dog = _fetch._Watchdog(0.2)
        dog.watch(Conn())
        left.settimeout(30)
        assert left.recv(10) == b""  # returned by the shutdown, not the 30 s timeout
        assert dog.expired
    finally:
        left.close()
        right.close()


# -- file:// mirrors, schemes, and the limits' values ----------------------------------------

@pytest.fixture
def mirror(tmp_path, files):
    """A file:// mirror folder holding the test file (a test may replace it)."""
    folder = tmp_path / "mirror"
    (folder / TEST_FILE).parent.mkdir(parents=True)
    (folder / TEST_FILE).write_bytes(files[f"/{TEST_FILE}"])
    return folder


def test_a_file_mirror_is_read_and_checked(home, mirror):
    path = fetch_file(TEST_FILE, base_url=mirror.as_uri())
    assert path == home / TEST_FILE
    assert hashlib.sha256(path.read_bytes()).hexdigest() == KNOWN[TEST_FILE][0]
    (home / TEST_FILE).unlink()
    (mirror / TEST_FILE).write_bytes(b"not the file")
    _refused(r"the body ended after 12 of 182971 bytes", base_url=mirror.as_uri())
    assert _left_in(home) == ["occupancy"]  # the folder was there; no partial file


def _unblock_a_reader(fifo):
    """Open ``fifo`` for writing and close it: a reader blocked in open() then reads EOF."""
    try:
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
    except OSError:  # no reader: nothing was waiting on it
        pass


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this platform")
def test_a_fifo_in_a_file_mirror_is_refused_not_waited_on(home, mirror):
    fifo = mirror / TEST_FILE
    fifo.unlink()
    os.mkfifo(fifo)
    # a guard for a regression only: a reader stuck in open() gets EOF after a while, so the
    # test fails on the message (an empty body) instead of hanging
    guard = threading.Timer(20, _unblock_a_reader, (fifo,))
    guard.daemon = True
    guard.start()
    try:
        msg = _refused("is a FIFO, not a regular file", base_url=mirror.as_uri(), deadline=5)
    finally:
        guard.cancel()
    assert str(fifo) in msg and not home.exists()


@pytest.mark.parametrize("what, kind", [("folder", "a folder"), ("device", "a device")])
def test_a_folder_or_a_device_in_a_file_mirror_is_refused(home, mirror, what, kind):
    target = mirror / TEST_FILE
    target.unlink()
    if what == "folder":
        target.mkdir()
    else:
        if not os.path.exists("/dev/zero"):
            pytest.skip("no /dev/zero")
        target.symlink_to("/dev/zero")  # an endless body, if it were read
    _refused(f"is {kind}, not a regular file", base_url=mirror.as_uri())
    assert not home.exists()


def test_a_file_mirror_with_a_host_or_a_missing_file(home, mirror):
    _refused("names the host 'example.org'", base_url="file://example.org" + str(mirror))
    _refused("FileNotFoundError", base_url=(mirror / "elsewhere").as_uri())
    assert not home.exists()


def test_only_http_https_and_file_addresses_are_read(home, monkeypatch):
    with pytest.raises(DataDownloadError, match=r"^base_url must be an http://, https:// or "
                                                r"file:// address, got 'ftp://127.0.0.1/d'"):
        fetch_file(TEST_FILE, base_url="ftp://127.0.0.1/d")
    with pytest.raises(DataDownloadError, match="^base_url must be a str"):
        fetch_file(TEST_FILE, base_url=b"http://127.0.0.1")
    monkeypatch.setenv("SKAUTOMATA_DATA_URL", "data:text/plain,x")
    with pytest.raises(DataDownloadError, match="^SKAUTOMATA_DATA_URL must be an http://"):
        fetch_file(TEST_FILE)
    assert not home.exists()


@pytest.mark.parametrize("name", ["timeout", "deadline"])
@pytest.mark.parametrize("value", [0, -1.0, np.nan, -np.inf, True, "30", None])
def test_a_limit_that_is_not_a_positive_number_is_named(home, name, value):
    with pytest.raises(ValueError, match=rf"^{name} must be a positive number of seconds "
                                         r"\(inf for no limit\)"):
        fetch_file(TEST_FILE, **{name: value})
    assert not home.exists()


def test_inf_means_no_limit(home, serve, monkeypatch):
    errors = []
    monkeypatch.setattr(threading, "excepthook", errors.append)
    server = serve()
    path = fetch_file(TEST_FILE, base_url=server.url, timeout=np.float64(np.inf),
                      deadline=float("inf"))
    assert hashlib.sha256(path.read_bytes()).hexdigest() == KNOWN[TEST_FILE][0]
    for thread in threading.enumerate():  # a failing watchdog has reported by its end
        if isinstance(thread, threading.Timer):
            thread.join()
    assert errors == []
    # no read timeout: the deadline alone still stops a server that never answers
    (home / TEST_FILE).unlink()
    server = serve({f"/{TEST_FILE}": "silent"})
    _refused("no answer within the deadline of 0.5 s", base_url=server.url,
             timeout=np.inf, deadline=0.5)
