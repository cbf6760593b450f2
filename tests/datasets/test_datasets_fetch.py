"""Real data for every user: missing files are downloaded with checksums, from a local server here.

A local HTTP server (``http.server`` in a thread) serves a copy of the offline data folder, and
``SKAUTOMATA_DATA_URL`` points the downloader at it; no test reaches the internet.
"""

import functools
import http.server
import shutil
import threading

import numpy as np
import pytest

from skautomata.datasets import (DataDownloadError, fetch_file, get_data_home, load_occupancy,
                                 load_wall_following)
from skautomata.datasets._fetch import REGISTRY
from skautomata.datasets._paths import shared_data_dir

SHARED = shared_data_dir()
needs_shared = pytest.mark.skipif(not all((SHARED / f).is_file() for f in REGISTRY),
                                  reason=f"offline copy of the real data not available: {SHARED}")


class _Server:
    """Serve ``root`` on 127.0.0.1 and record the requested paths."""

    def __init__(self, root):
        self.requests = []
        log = self.requests

        class Handler(http.server.SimpleHTTPRequestHandler):
            def log_message(self, *args):
                log.append(self.path)

        handler = functools.partial(Handler, directory=str(root))
        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join()


@pytest.fixture
def mirror(tmp_path):
    """A copy of the offline data (so that a test may corrupt it), served over HTTP."""
    root = tmp_path / "mirror"
    for rel in REGISTRY:
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(SHARED / rel, root / rel)
    server = _Server(root)
    yield root, server
    server.close()


@needs_shared
def test_missing_files_are_downloaded_checked_and_then_read_locally(tmp_path, monkeypatch,
                                                                      mirror):
    root, server = mirror
    home = tmp_path / "home"
    monkeypatch.setenv("SKAUTOMATA_DATA", str(home))
    monkeypatch.setenv("SKAUTOMATA_DATA_URL", server.url)
    assert get_data_home() == home
    got = load_occupancy(subset="all")
    want = load_occupancy(SHARED / "occupancy", subset="all")
    np.testing.assert_array_equal(got.data, want.data)
    np.testing.assert_array_equal(got.target, want.target)
    wall = load_wall_following()
    np.testing.assert_array_equal(wall.data, load_wall_following(SHARED / "wall_following").data)
    for rel in REGISTRY:
        assert (home / rel).read_bytes() == (SHARED / rel).read_bytes()
    assert sorted(server.requests) == sorted(f"/{rel}" for rel in REGISTRY)
    # second use: read from the data home, nothing downloaded again
    load_occupancy(subset="test")
    load_wall_following()
    assert len(server.requests) == len(REGISTRY)


@needs_shared
def test_a_file_that_does_not_match_its_checksum_is_refused_and_not_kept(tmp_path, monkeypatch,
                                                                          mirror):
    root, server = mirror
    bad = root / "occupancy" / "datatest.txt"
    bad.write_bytes(bad.read_bytes().replace(b"23.7", b"23.8", 1))
    home = tmp_path / "home"
    monkeypatch.setenv("SKAUTOMATA_DATA", str(home))
    monkeypatch.setenv("SKAUTOMATA_DATA_URL", server.url + "/")
    with pytest.raises(DataDownloadError, match="does not match the checksum") as info:
        load_occupancy(subset="test")
    msg = str(info.value)
    assert "occupancy/datatest.txt" in msg and REGISTRY["occupancy/datatest.txt"][0] in msg
    assert "SKAUTOMATA_DATA_URL" in msg and len(msg.splitlines()) == 1
    assert not (home / "occupancy" / "datatest.txt").exists()
    assert isinstance(info.value, ValueError)


@needs_shared
def test_nothing_is_downloaded_when_the_offline_copy_exists(monkeypatch, mirror):
    _, server = mirror
    monkeypatch.delenv("SKAUTOMATA_DATA", raising=False)
    monkeypatch.setenv("SKAUTOMATA_DATA_URL", server.url)
    assert get_data_home() == SHARED  # the offline copy is looked at first
    load_occupancy(subset="all")
    load_wall_following()
    assert fetch_file("occupancy/datatest.txt") == SHARED / "occupancy" / "datatest.txt"
    assert server.requests == []


def test_unreachable_server_is_a_clear_error(tmp_path, monkeypatch):
    server = _Server(tmp_path)  # serves an empty folder: every file is a 404
    try:
        monkeypatch.setenv("SKAUTOMATA_DATA", str(tmp_path / "home"))
        monkeypatch.setenv("SKAUTOMATA_DATA_URL", server.url)
        with pytest.raises(DataDownloadError, match="cannot download wall_following/") as info:
            load_wall_following()
        assert "404" in str(info.value) and len(str(info.value).splitlines()) == 1
    finally:
        server.close()
    with pytest.raises(ValueError, match="unknown data file"):
        fetch_file("nope/file.txt")


def test_the_offline_copy_is_never_written_into(tmp_path, monkeypatch):
    """The offline copy lacks a file: the download goes to the user cache, not into it."""
    from skautomata.datasets import _fetch

    offline, cache, calls = tmp_path / "offline", tmp_path / "cache", []
    offline.mkdir()
    monkeypatch.delenv("SKAUTOMATA_DATA", raising=False)
    monkeypatch.setattr(_fetch, "get_data_home", lambda data_home=None: offline)
    monkeypatch.setattr(_fetch, "shared_data_dir", lambda: offline)
    monkeypatch.setattr(_fetch, "user_cache_dir", lambda: cache)
    monkeypatch.setattr(_fetch, "_download", lambda rel, target, base: calls.append(target))
    fetch_file("occupancy/datatest.txt")
    assert calls == [cache]
