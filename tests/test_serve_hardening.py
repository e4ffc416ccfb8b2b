"""adl-exec serve under hostile input (issue 13): bounded lines, capped and timed connections,
token rules, confined files, and replies that never carry a file's contents.

Loopback only, small bounded loops, no timed assertions (timeouts are parameters set short)."""

import io
import json
import os
import socket
import threading
import time

import pytest
from sim_helpers import ROOT

from adl_exec.cli import main
from adl_exec.confine import default_roots
from adl_exec.controls import Controls
from adl_exec.serve import Executive, Limits, open_listener, serve
from adl_exec.serve_auth import TokenError
from adl_exec.serve_socket import close_listener

TOKEN = "0123456789abcdef-token"
MARKER = "SECRET-MARKER-5e1f"


class Client:
    def __init__(self, address, family=socket.AF_UNIX):
        self.sock = socket.socket(family, socket.SOCK_STREAM)
        self.sock.settimeout(30)
        self.sock.connect(address)
        self.file = self.sock.makefile("rb")

    def send(self, data: bytes) -> None:
        self.sock.sendall(data)

    def reply(self):
        line = self.file.readline()
        return json.loads(line) if line else None

    def ask(self, line: str):
        self.send(line.encode() + b"\n")
        return self.reply()

    def close(self):
        self.file.close()
        self.sock.close()


@pytest.fixture
def listen(tmp_path):
    """listen(limits=..., token=..., tcp=...) -> (executive, server, address, family)."""
    servers = []

    def make(limits=None, token=None, tcp=False, roots=None):
        exe = Executive(ROOT / "trees", runs_root=tmp_path / "runs", roots=roots)
        if tcp:
            server, where = open_listener(exe, tcp_port=0, token=token, limits=limits)
            address, family = server.server_address, socket.AF_INET
        else:
            path = str(tmp_path / f"s{len(servers)}.sock")
            server, where = open_listener(exe, unix_path=path, token=token, limits=limits)
            address, family = path, socket.AF_UNIX
        servers.append((exe, server))
        server.where = where
        return exe, server, address, family

    yield make
    for exe, server in servers:
        if exe.running():
            exe.handle("stop")
        exe.wait(60)
        close_listener(server)


def test_over_long_socket_line_is_refused_and_the_connection_closed(listen):
    _, _, address, family = listen()
    c = Client(address, family)
    c.send(b"x" * (70 * 1024) + b"\n")
    r = c.reply()
    assert not r["ok"] and "longer than 65536 bytes" in r["error"]
    assert c.file.readline() == b""          # closed by the server
    c.close()
    c = Client(address, family)              # the server goes on
    assert c.ask("status")["ok"]
    c.close()


def test_a_line_of_exactly_the_limit_is_accepted(listen):
    _, _, address, family = listen(Limits(max_line_bytes=1000))
    c = Client(address, family)
    r = c.ask("s" * 1000)
    assert not r["ok"] and "no task matches" in r["error"] and len(r["error"]) < 300
    r = c.ask("s" * 1001)
    assert not r["ok"] and "longer than 1000 bytes" in r["error"]
    c.close()


def test_malformed_bytes_and_abrupt_disconnects_do_not_end_the_server(listen):
    _, _, address, family = listen()
    c = Client(address, family)
    c.send(b"\xc3\x28 make \xa0\xa1 tea\n")
    assert c.reply()["ok"] is False          # bad UTF-8: no task matches, no crash
    c.send(b"\xff\xfe\x00status\n")
    assert c.reply()["ok"] is False          # bad bytes become U+FFFD: not a command
    c.send(b"\x00status\x00\n")
    assert c.reply()["running"] is False     # NUL bytes are dropped
    c.close()
    for _ in range(20):                      # half a line, then gone
        c = Client(address, family)
        try:
            c.send(b"open the do")
        except (BrokenPipeError, ConnectionResetError):
            pass   # over the connection limit, the server closed it first: refused is fine
        c.sock.close()
    # the server lives on; the gone connections' handler threads free their slots soon after
    # (on a loaded machine a status asked at once may still be refused as over the limit)
    reply = None
    for _ in range(100):
        c = Client(address, family)         # a dead server refuses the connection: that fails
        try:
            reply = c.ask("status")
        except (BrokenPipeError, ConnectionResetError):
            c.sock.close()                   # refused over the limit and closed before the
            time.sleep(0.1)                  # request was written (a loaded machine, CI)
            continue
        c.close()
        if reply is not None and reply["ok"]:
            break
        assert reply is not None and "too many connections" in reply["error"], reply
        time.sleep(0.1)
    assert reply is not None and reply["ok"], reply
    c.close()


def test_connections_over_the_cap_are_refused_at_once(listen):
    _, _, address, family = listen(Limits(max_clients=3))
    base_threads = threading.active_count()
    held = [Client(address, family) for _ in range(3)]
    for c in held:
        assert c.ask("status")["ok"]         # each holds a slot
    refused = []
    for _ in range(30):
        c = Client(address, family)
        r = c.reply()                        # sent at accept, before any command
        assert not r["ok"] and "too many connections (at most 3)" in r["error"]
        assert c.file.readline() == b""
        refused.append(c)
    assert threading.active_count() <= base_threads + 3
    for c in refused:
        c.close()
    held.pop().close()                       # a slot frees once its handler sees the close
    for _ in range(200):
        c = Client(address, family)
        try:
            r = c.ask("status")
        except OSError:                      # refused and closed before our line went out
            r = None
        c.close()
        if r is not None and r["ok"]:
            break
    assert r is not None and r["ok"]
    for c in held:
        c.close()


def test_no_auth_within_the_timeout_closes_the_connection(listen):
    _, _, address, family = listen(Limits(auth_timeout_s=0.2), token=TOKEN, tcp=True)
    c = Client(address, family)
    r = c.reply()                            # nothing sent
    assert not r["ok"] and "no 'auth TOKEN' within 0.2 s" in r["error"]
    assert c.file.readline() == b""
    c.close()
    c = Client(address, family)
    c.send(b"auth 0123")                     # a dribbled, never-finished line times out too
    assert "timed out" in c.reply()["error"]
    c.close()


def test_idle_authenticated_connection_times_out(listen):
    _, _, address, family = listen(Limits(idle_timeout_s=0.2), token=TOKEN, tcp=True)
    c = Client(address, family)
    assert c.ask(f"auth {TOKEN}")["ok"]
    assert c.ask("status")["ok"]
    r = c.reply()
    assert not r["ok"] and "idle for 0.2 s" in r["error"]
    c.close()


def test_wrong_token_of_the_same_length_is_refused_in_constant_time(listen, monkeypatch):
    import hmac
    calls = []
    real = hmac.compare_digest
    monkeypatch.setattr(hmac, "compare_digest", lambda a, b: calls.append(1) or real(a, b))
    _, server, address, family = listen(token=TOKEN, tcp=True)
    wrong = TOKEN[:-1] + ("x" if TOKEN[-1] != "x" else "y")
    assert len(wrong) == len(TOKEN)
    c = Client(address, family)
    r = c.ask(f"auth {wrong}")
    assert not r["ok"] and c.file.readline() == b""
    c.close()
    c = Client(address, family)
    assert not c.ask("status")["ok"]         # a command before auth
    c.close()
    c = Client(address, family)
    assert c.ask(f"auth {TOKEN}")["ok"] and c.ask("status")["running"] is False
    c.close()
    assert len(calls) >= 2
    assert TOKEN not in server.where         # the banner never repeats a given token


def test_short_tokens_are_refused(tmp_path, capsys):
    exe = Executive(ROOT / "trees", runs_root=tmp_path / "runs")
    with pytest.raises(TokenError):
        open_listener(exe, tcp_port=0, token="a")
    with pytest.raises(TokenError):
        open_listener(exe, tcp_port=0, token="fifteen-bytes!!")
    assert main(["serve", "--tcp", "0", "--token", "a"]) == 2
    err = capsys.readouterr().err
    assert "at least 16 bytes" in err and "Traceback" not in err


def test_a_generated_token_goes_to_a_private_file_not_the_banner(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path / "not-there"))
    exe = Executive(ROOT / "trees", runs_root=tmp_path / "runs")
    server, where = open_listener(exe, tcp_port=0)
    try:
        path = server.tokens.file
        token = path.read_text().strip()
        assert len(token) >= 32 and token not in where and str(path) in where
        assert os.stat(path).st_mode & 0o777 == 0o600
        assert os.stat(path.parent).st_mode & 0o077 == 0
        c = Client(server.server_address, socket.AF_INET)
        assert c.ask(f"auth {token}")["ok"]
        c.close()
    finally:
        close_listener(server)
    assert not path.exists()


def test_a_token_file_readable_by_others_is_refused(tmp_path):
    f = tmp_path / "token"
    f.write_text(TOKEN + "\n")
    f.chmod(0o644)
    assert main(["serve", "--tcp", "0", "--token-file", str(f)]) == 2
    f.chmod(0o600)
    exe = Executive(ROOT / "trees", runs_root=tmp_path / "runs")
    server, where = open_listener(exe, tcp_port=0, token_file=f)
    try:
        assert server.token == TOKEN and TOKEN not in where
    finally:
        close_listener(server)
    assert f.exists()                        # the user's own file is kept


def _leak_setup(tmp_path):
    """An allowed folder with trees pointing at a secret outside it and at system files."""
    allowed, outside = tmp_path / "allowed", tmp_path / "outside"
    allowed.mkdir()
    outside.mkdir()
    (outside / "secret.yaml").write_text(f"{MARKER}: [1, 2\nkey: {MARKER}-line-2\n")
    (allowed / "broken.yaml").write_text(f"domain: x\n{MARKER}-inside: [unclosed\n")
    trees = {
        "system.yaml": "task: leak\ndomain: /etc/passwd\nworld: /etc/shadow\ntree: {}\n",
        "outside.yaml": "task: leak\ndomain: ../outside/secret.yaml\n"
                        "world: ../outside/secret.yaml\ntree: {}\n",
        "inside.yaml": "task: leak\ndomain: broken.yaml\nworld: broken.yaml\ntree: {}\n",
    }
    for name, text in trees.items():
        (allowed / name).write_text(text)
    return allowed, outside, list(trees)


def _secret_lines() -> list[str]:
    lines = [MARKER]
    for sys_file in ("/etc/passwd", "/etc/shadow"):
        try:
            with open(sys_file, encoding="utf-8", errors="replace") as f:
                lines += [ln.strip() for ln in f if len(ln.strip()) > 8]
        except OSError:
            pass
    return lines


def test_replies_and_status_never_carry_file_contents(tmp_path, monkeypatch):
    allowed, outside, trees = _leak_setup(tmp_path)
    monkeypatch.chdir(tmp_path)
    exe = Executive(ROOT / "trees", runs_root=tmp_path / "runs",
                    roots=default_roots(allow=[allowed]))
    secrets_ = _secret_lines()
    replies = []
    for name in trees:
        r = exe.handle(f"allowed/{name}")
        assert not r["ok"] and "run `adl-exec validate allowed/" in r["error"], r
        assert "error" in r["error"] and ":" in r["error"]
        replies.append(r)
        exe._run(allowed / name, Controls())   # the task thread's own load: status is clean
        replies.append(exe.handle("status"))
    r = exe.handle("outside/secret.yaml")
    assert not r["ok"] and r["error"].startswith("refused: outside/secret.yaml is outside")
    replies.append(r)
    text = json.dumps(replies)
    for line in secrets_:
        assert line not in text
    first = replies[0]["error"]
    assert "the task files have" in first and "first at allowed/system.yaml:" in first


def test_stdin_long_lines_and_bad_bytes_do_not_end_serve(tmp_path):
    exe = Executive(ROOT / "trees", runs_root=tmp_path / "runs")
    lines = ("a" * 5000 + "\n" + "a" * 5000 + ".yaml\n" + "b" * 200_000 + "\n" + "a/" * 2500
             + "\nstatus\nquit\n")
    out = io.StringIO()
    assert serve(exe, stdin=io.StringIO(lines), stdout=out,
                 unix_path=str(tmp_path / "t.sock")) == 0
    replies = [json.loads(line) for line in out.getvalue().splitlines()]
    assert [r["ok"] for r in replies[1:]] == [False, False, False, False, True, True]
    assert "line longer than 65536 bytes refused" in replies[3]["error"]
    assert replies[5]["running"] is False and replies[6]["message"] == "bye"
    assert max(len(line) for line in out.getvalue().splitlines()) < 1000


def test_stdin_as_bytes_with_bad_utf8_and_nul(tmp_path):
    exe = Executive(ROOT / "trees", runs_root=tmp_path / "runs")
    raw = io.TextIOWrapper(io.BytesIO(b"\xff\xfe\x80\n\x00status\x00\n" + b"c" * 300_000
                                      + b"\nquit\n"), encoding="utf-8")
    out = io.StringIO()
    serve(exe, stdin=raw, stdout=out, unix_path=str(tmp_path / "b.sock"))
    replies = [json.loads(line) for line in out.getvalue().splitlines()]
    assert replies[1]["ok"] is False and replies[2]["running"] is False
    assert "longer than" in replies[3]["error"] and replies[4]["message"] == "bye"


def test_a_long_socket_line_is_never_buffered_whole():
    from adl_exec.serve_io import LineTooLong, SocketLines
    a, b = socket.socketpair()
    try:
        def send():
            try:
                a.sendall(b"z" * 300_000)
            except OSError:                  # the reader stopped and closed: expected
                pass

        sender = threading.Thread(target=send, daemon=True)
        sender.start()
        lines = SocketLines(b, max_line_bytes=1000)
        with pytest.raises(LineTooLong):
            lines.readline(30)
        assert len(lines.buffer) <= 1000 + SocketLines.CHUNK
    finally:
        b.close()
        sender.join(30)
        a.close()


def test_a_long_stdin_line_is_read_in_bounded_pieces():
    from adl_exec.serve_io import stream_lines
    sizes = []

    class Spy(io.BytesIO):
        def readline(self, size=-1):
            sizes.append(size)
            return super().readline(size)

    got = list(stream_lines(Spy(b"q" * 1_000_000 + b"\nstatus\n"), max_line=1000))
    assert got == [None, "status"]
    assert sizes and all(0 < s <= 1001 for s in sizes)


def test_no_command_line_makes_handle_raise(tmp_path):
    from hypothesis import given, settings
    from hypothesis import strategies as st
    (tmp_path / "trees").mkdir()               # no tasks: nothing random can start one
    exe = Executive(tmp_path / "trees", runs_root=tmp_path / "runs")

    @settings(max_examples=200, deadline=None, derandomize=True)
    @given(st.text(max_size=300) | st.binary(max_size=300).map(
        lambda b: b.decode("utf-8", "replace")) | st.sampled_from(
        ["a.yaml", "../../etc/passwd.yaml", "/dev/zero.yaml", "x\x00.yaml", "a" * 5000 + ".yml",
         "status", "stop", "pause", "help"]))
    def check(line):
        reply = exe.handle(line)
        assert isinstance(reply["ok"], bool)
        assert len(json.dumps(reply)) < 2000
        assert not exe.closed.is_set() or line.strip().lower() in ("quit", "exit")
        exe.closed.clear()

    check()
