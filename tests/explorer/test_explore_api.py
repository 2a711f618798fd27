"""The explorer's server without a browser: every preset and control against the public
API (tests/support/explorer_reference.py), random page states through the TOML export
and the CLI, the server's refusals (Host, Origin, bodies, unknown keys, the work budget,
cancellation) and its answers, always JSON and never a 500 for a request."""
import json
import math
import os
import socket
import threading
import time

import numpy as np
import pytest
import tomllib
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import shoulderfire as sf
from explorer_reference import api_headline, api_objects
from shoulderfire.command.cli import main
from shoulderfire.inputs.ammunition import CARTRIDGES
from shoulderfire.inputs.control import CONTROLS
from shoulderfire.inputs.devices import DEVICES
from shoulderfire.inputs.mechanism import BUFFERS, GROUP_FIELDS

pytest.importorskip("starlette")
pytest.importorskip("uvicorn")
from shoulderfire.explorer import app as A
from shoulderfire.explorer import state as S
from shoulderfire.explorer import work as W
from shoulderfire.explorer.app import Server

pytestmark = pytest.mark.filterwarnings("ignore::shoulderfire.ParameterWarning")


class _Client:
    """Plain HTTP/1.1 to the real server on 127.0.0.1, headers and body as given."""

    def __init__(self, server):
        self.host, self.port = server.host, server.port

    def raw(self, request: bytes, timeout=30.0):
        with socket.create_connection((self.host, self.port), timeout=timeout) as s:
            s.sendall(request)
            data = b""
            while True:
                piece = s.recv(65536)
                if not piece:
                    break
                data += piece
        head, _, body = data.partition(b"\r\n\r\n")
        status = int(head.split(b" ")[1])
        lines = head.decode().split("\r\n")[1:]
        return status, {k.lower(): v for k, v in (line.split(": ", 1) for line in lines)}, body

    def post(self, path, payload=None, body=None, headers=None):
        body = json.dumps(payload).encode() if body is None else body
        h = {"Host": f"{self.host}:{self.port}", "Content-Type": "application/json",
             "Content-Length": str(len(body)), "Connection": "close", **(headers or {})}
        req = f"POST {path} HTTP/1.1\r\n" + "".join(f"{k}: {v}\r\n" for k, v in h.items()) + "\r\n"
        status, head, out = self.raw(req.encode() + body)
        return status, head, out

    def json(self, path, payload=None, **kw):
        status, head, out = self.post(path, payload, **kw)
        assert head["content-type"].startswith("application/json"), (status, out[:200])
        return status, json.loads(out)

    def get(self, path, headers=None):
        h = {"Host": f"{self.host}:{self.port}", "Connection": "close", **(headers or {})}
        req = f"GET {path} HTTP/1.1\r\n" + "".join(f"{k}: {v}\r\n" for k, v in h.items()) + "\r\n"
        return self.raw(req.encode())


@pytest.fixture(scope="module")
def server():
    s = Server("127.0.0.1", 0).start()
    yield s
    s.stop()


@pytest.fixture(scope="module")
def client(server):
    return _Client(server)


def _burst(client, state):
    status, out = client.json("/api/burst", {"state": state})
    assert status == 200 and "ok" in out, out
    return out["ok"]


def _assert_headline_is_the_api(view, state):
    ref = api_headline(state)
    for k, v in ref.items():
        if isinstance(v, float) and math.isnan(v):  # strict JSON carries NaN (no cyclic rate) as null
            assert view["headline"][k] is None, (k, state)
            continue
        assert view["headline"][k] == v, (k, state)  # the same inputs solved: the same bits


# ------------------------------------------------------------------ presets and controls

PRESET_STATES = ([{"control": c, "rounds": 10} for c in CONTROLS]
                 + [{"control": c, "model": "spatial"} for c in CONTROLS]
                 + [{"device": d} for d in DEVICES] + [{"device": d, "model": "spatial"} for d in DEVICES]
                 + [{"cartridge": c} for c in CARTRIDGES]
                 + [{"mode": "automatic", "buffer": b, "rounds": 5} for b in BUFFERS]
                 + [{"mode": "semi", "pull_interval": 0.1, "rounds": 3}, {"mode": "automatic", "J_c": 1.2}])


@pytest.mark.parametrize("state", PRESET_STATES, ids=lambda s: "-".join(map(str, s.values())))
def test_every_preset_applies_and_shows_its_fields(client, state):
    view = _burst(client, state)
    _assert_headline_is_the_api(view, state)
    params, burst, target, *_ = api_objects(state)
    for c in S.CONTROLS_TABLE:
        if c.filled_by is None or c.key not in view["shown"]:
            continue
        group = burst.group or sf.OperatingGroup()  # mode fixed shows the group's defaults
        obj = params if c.key in params.FIELDS else group if c.key in GROUP_FIELDS else burst
        want = getattr(obj, c.key)
        shown = view["shown"][c.key]
        assert (shown == "inf" and want == math.inf) or shown == want, (c.key, shown, want)
    assert view["overridden"] == []


def test_the_issue_presets_give_the_api_numbers(client):
    assert _burst(client, {"device": "three-port-brake"})["headline"]["peak_shoulder_force_N"] == pytest.approx(
        241.2, abs=0.05)
    trained = _burst(client, {"control": "trained", "rounds": 10})
    assert trained["headline"]["climb_last_mrad"] == pytest.approx(7.59, abs=0.005)
    cart = _burst(client, {"cartridge": "5.56x45-M855"})
    assert cart["shown"]["impulse"] == sf.Burst.from_cartridge(cartridge="5.56x45-M855").impulse != 6.0


@pytest.mark.parametrize("preset,field,value", [("control", "Kp_theta", 40.0), ("control", "tau_c", 0.09),
                                                ("device", "eta", 0.2), ("cartridge", "impulse", 4.5)])
def test_a_field_set_after_its_preset_overrides_it_visibly(client, preset, field, value):
    choice = {"control": "trained", "device": "three-port-brake", "cartridge": "7.62x51-M80"}[preset]
    state = {preset: choice, field: value}
    view = _burst(client, state)
    assert view["shown"][field] == value and view["overridden"] == [field]
    _assert_headline_is_the_api(view, state)


NUMERIC = [c for c in S.CONTROLS_TABLE if c.choices is None]


@pytest.mark.parametrize("control", NUMERIC, ids=lambda c: c.key)
@pytest.mark.parametrize("where", [0.2, 0.85])
def test_every_control_is_solved_as_shown(client, control, where):
    display = control.low + where * (control.high - control.low)
    display = round(display) if control.integer else float(f"{display:.3g}")
    value = display if control.integer else display / control.scale
    state = {control.key: value, **({"model": "spatial"} if control.spatial else {}),
             **({"target": "rectangle"} if control.key in ("width", "height") else {}),
             **({"mode": "semi" if control.key == "pull_interval" else "automatic"}
                if control.group == "mechanism" else {})}
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        params, burst, *_ = api_objects(state)
        solved = sf.simulate(params, burst).success
    if not solved:  # an unstable aim loop (a high gain on the passive delay): refused with the API's reason
        status, out = client.json("/api/burst", {"state": state})
        assert status == 200 and "unstable" in out["error"]
        return
    view = _burst(client, state)
    assert view["shown"][control.key] == value
    _assert_headline_is_the_api(view, state)


def test_the_shown_values_are_every_control_of_the_model(client):
    planar = _burst(client, {})["shown"]
    spatial = _burst(client, {"model": "spatial"})["shown"]
    assert set(spatial) == set(S.CONTROL_KEYS)
    assert set(planar) == {c.key for c in S.CONTROLS_TABLE if not c.spatial}


# ------------------------------------------------------------------ random states round-trip

_VALUE = {c.key: (st.integers(int(c.low), int(c.high)) if c.integer else
                  st.floats(c.low, c.high).map(lambda x, c=c: float(f"{x:.4g}") / c.scale))
          for c in NUMERIC}


@st.composite
def page_states(draw):
    state = {c.key: draw(st.sampled_from(c.choices)) for c in S.CONTROLS_TABLE
             if c.choices is not None and draw(st.booleans())}
    spatial = state.get("model") == "spatial"
    keys = [c.key for c in NUMERIC if spatial or not c.spatial]
    for k in draw(st.lists(st.sampled_from(keys), unique=True, max_size=8)):
        state[k] = draw(_VALUE[k])
    state["rounds"] = min(state.get("rounds", 3), 12)
    return state


@settings(max_examples=int(os.environ.get("SHOULDERFIRE_HYPOTHESIS_EXAMPLES", "25")), deadline=None,
          derandomize=os.environ.get("SHOULDERFIRE_HYPOTHESIS_RANDOM") != "1",
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(state=page_states())
def test_random_states_round_trip_through_the_toml_the_cli_and_the_api(client, tmp_path_factory, state):
    status, out = client.json("/api/burst", {"state": state})
    assert status == 200
    if "error" in out:  # a state the API refuses (a mass matrix, a shot past the period): named, never a 500
        assert isinstance(out["error"], str) and out["error"]
        return
    view = out["ok"]
    _assert_headline_is_the_api(view, state)
    status, head, toml = client.post("/api/scenario", {"state": state})
    assert status == 200 and head["content-type"].startswith("application/toml")
    path = tmp_path_factory.mktemp("scenario") / "page.toml"
    path.write_bytes(toml)
    tables = tomllib.loads(toml.decode())
    assert tables["simulate"] == {"range_m": view["shown"]["range_m"], "aim_sd_mrad": view["shown"]["aim_sd_mrad"]}
    import contextlib
    import io
    import warnings

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the CLI prints the API's warnings; the numbers are compared
        assert main(["simulate", "--config", str(path), "--json", "-q"]) == 0
    record = json.loads(buf.getvalue())
    h = view["headline"]
    assert record["climb_last_mrad"] == h["climb_last_mrad"]
    assert record["shoulder"]["peak_shoulder_force_N"] == h["peak_shoulder_force_N"]
    assert (record["hits"]["first"], record["hits"]["any"], record["hits"]["expected"]) == (
        h["p_first"], h["p_any"], h["expected_hits"])


def test_the_export_keeps_the_aim_error(client, tmp_path, capsys):
    state = {"aim_sd_mrad": 2.0}
    view = _burst(client, state)
    status, _, toml = client.post("/api/scenario", {"state": state})
    path = tmp_path / "s.toml"
    path.write_bytes(toml)
    assert main(["simulate", "--config", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["hits"]["any"] == view["headline"]["p_any"]
    assert view["headline"]["p_any"] < _burst(client, {})["headline"]["p_any"]


# ------------------------------------------------------------------ errors with their field


@pytest.mark.parametrize("state,field", [({"aim_sd_mrad": -1.0}, "aim_sd_mrad"), ({"rounds": float("nan")}, "rounds"),
                                         ({"K1": -5.0}, "K1"), ({"K1": "abc"}, "K1"), ({"rate_rpm": 0.0}, "rate_rpm"),
                                         ({"Kp_psi": 3.0}, "Kp_psi"), ({"range_m": 2e6}, "range_m"),
                                         ({"dispersion_mrad": -1.0}, "dispersion_mrad"),
                                         ({"Tmax_theta": -1.0}, "Tmax_theta"), ({"target": "door"}, "target")])
def test_a_bad_value_comes_back_with_its_field(client, state, field):
    body = json.dumps({"state": state}).encode()  # NaN and Infinity as Python's json writes them
    status, out = client.json("/api/burst", body=body)
    assert status == 200 and out["field"] == field, out
    assert "Traceback" not in out["error"]


def test_infinite_saturation_is_allowed_as_inf(client):
    assert _burst(client, {"Tmax_theta": "inf", "control": "trained"})["shown"]["Tmax_theta"] == "inf"


def test_core_errors_carry_field_and_row_as_attributes():
    import pickle

    with pytest.raises(sf.InputError) as info:
        sf.Params(K1=-1.0)
    assert info.value.field == "K1" and info.value.row is None
    with pytest.raises(sf.InputError) as info:
        sf.simulate_batch({"C2": np.array([60.0, 60.0, -3.0])})
    assert info.value.field == "C2" and info.value.row == 2
    back = pickle.loads(pickle.dumps(info.value))
    assert (type(back), str(back), back.field, back.row) == (sf.InputError, str(info.value), "C2", 2)
    with pytest.raises(sf.InputError) as info:
        sf.simulate(rtol=-1.0)
    assert info.value.field == "rtol"


# ------------------------------------------------------------------ the server's refusals


def test_the_page_and_its_assets_are_served_locally(client):
    status, head, body = client.get("/")
    assert status == 200 and b"explore.js" in body
    for asset in ("/static/explore.js", "/static/explore.css"):
        assert client.get(asset)[0] == 200
    page = body.decode() + client.get("/static/explore.js")[2].decode()
    assert "http://" not in page.replace("http://www.w3.org/2000/svg", "") and "https://" not in page


def test_the_page_reads_its_caps_and_defaults_from_the_schema(client):
    status, head, body = client.get("/api/schema")
    schema = json.loads(body)
    assert schema["caps"]["population"] == S.MAX_POPULATION
    knobs = {k["key"]: k for v in schema["requests"].values() for k in v}
    assert knobs["population_n"]["high"] == S.MAX_POPULATION and knobs["tornado_points"]["high"] == S.MAX_OAT_POINTS
    html = client.get("/")[2].decode()
    script = client.get("/static/explore.js")[2].decode()
    assert "<input" not in html and "max=" not in html  # every input is built from the schema
    for number in (S.MAX_POPULATION, S.MAX_ROUNDS, S.MAX_OAT_POINTS):
        import re

        assert not re.search(rf"\b{number}\b", html + script), number


@pytest.mark.parametrize("headers,code", [
    ({"Host": "evil.example:80"}, 421), ({"Host": "rebind.attacker.test"}, 421),
    ({"Origin": "http://evil.example"}, 403), ({"Sec-Fetch-Site": "cross-site"}, 403),
    ({"Content-Type": "text/plain"}, 415)])
def test_foreign_hosts_and_cross_site_requests_are_refused(client, headers, code):
    status, out = client.json("/api/burst", {"state": {}}, headers=headers)
    assert status == code and "error" in out
    if "Host" in headers:
        status, head, _ = client.get("/", headers=headers)
        assert status == 421


def test_same_origin_requests_pass(client):
    origin = f"http://{client.host}:{client.port}"
    status, out = client.json("/api/burst", {"state": {}}, headers={"Origin": origin, "Sec-Fetch-Site": "same-origin"})
    assert status == 200 and "ok" in out


def test_bodies_are_capped_read_in_pieces_and_timed(client, monkeypatch):
    # A declared 1 GB body with 8 bytes sent: refused at once, not awaited.
    t0 = time.perf_counter()
    status, out = client.json("/api/burst", body=b'{"a": 1}', headers={"Content-Length": str(10**9)})
    assert status == 413 and time.perf_counter() - t0 < 5
    # A chunked body over the cap: stopped at the cap.
    big = b'{"state": {}, "x": "' + b"a" * (A.MAX_BODY + 10) + b'"}'
    chunks = b"".join(b"%x\r\n%s\r\n" % (len(big[i:i + 8192]), big[i:i + 8192]) for i in range(0, len(big), 8192))
    req = (f"POST /api/burst HTTP/1.1\r\nHost: {client.host}:{client.port}\r\nContent-Type: application/json\r\n"
           "Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n").encode() + chunks + b"0\r\n\r\n"
    assert client.raw(req)[0] == 413
    # A body that never arrives: refused after the body timeout.
    monkeypatch.setattr(A, "BODY_TIMEOUT_S", 0.5)
    with socket.create_connection((client.host, client.port), timeout=10) as s:
        s.sendall((f"POST /api/burst HTTP/1.1\r\nHost: {client.host}:{client.port}\r\n"
                   "Content-Type: application/json\r\nContent-Length: 100\r\n\r\n{").encode())
        assert s.recv(4096).split(b" ")[1] == b"408"


@pytest.mark.parametrize("body", [b"[" * 60000, b"{", b"[1, 2]", b"\xff\xfe", b'"text"', b"{" * 30000 + b"}" * 30000])
def test_malformed_bodies_are_400_never_500(client, body):
    status, out = client.json("/api/burst", body=body)
    assert status == 400 and "error" in out


@pytest.mark.parametrize("view,payload", [("burst", {"state": {}, "nn": 20}), ("population", {"state": {}, "n": 20}),
                                          ("tornado", {"state": {}, "output": "climb_last"}),
                                          ("burst", {"state": [1, 2]})])
def test_unknown_request_keys_are_refused(client, view, payload):
    status, out = client.json(f"/api/{view}", payload)
    assert status == 400 and "error" in out


@pytest.mark.parametrize("view,payload,field", [
    ("population", {"population_n": S.MAX_POPULATION + 1}, "population_n"),
    ("population", {"population_n": 2.5}, "population_n"),
    ("population", {"population_sd": float("nan")}, "population_sd"),
    ("tornado", {"tornado_output": "nope"}, "tornado_output"),
    ("tornado", {"tornado_points": 99}, "tornado_points"),
    ("tornado", {"tornado_output": "psi_end"}, "tornado_output")])
def test_request_values_are_checked_with_their_field(client, view, payload, field):
    status, out = client.json(f"/api/{view}", body=json.dumps({"state": {}, **payload}).encode())
    assert status == 200 and out["field"] == field, out


def test_a_tornado_whose_solves_all_fail_is_an_answer(client):
    unstable = {"control": "passive", "tau_c": 0.3, "Kp_theta": 5000.0, "Kd_theta": 0.0, "rounds": 20}
    status, out = client.json("/api/tornado", {"state": unstable, "tornado_points": 3})
    assert status == 200
    if "ok" in out:
        assert all(r["failed"] > 0 for r in out["ok"]["rows"])
    else:
        assert out["error"]


def test_a_server_bug_is_a_500_that_says_so(client, monkeypatch):
    def broken(*a, **k):
        raise TypeError("a bug")

    monkeypatch.setitem(S.VIEWS, "burst", broken)
    status, out = client.json("/api/burst", {"state": {}})
    assert status == 500 and out["internal"] is True and "internal error" in out["error"] and out["field"] is None


def test_non_finite_values_in_an_answer_are_null():
    assert json.loads(A.json_bytes({"a": [1.0, float("nan"), float("inf")], "b": {"c": -math.inf}})) == {
        "a": [1.0, None, None], "b": {"c": None}}


def test_work_is_sized_before_it_starts():
    fixed = S.build({"rounds": S.MAX_ROUNDS}).burst
    assert S.Work.max_steps(S.MAX_POPULATION, fixed, "population_n") * S.MAX_POPULATION <= W.STEP_BUDGET
    one = S.build({"rounds": 1}).burst
    with pytest.raises(S.StateError) as info:
        S.Work.max_steps(W.PRICES["fixed"].rows_within(1) + 1, one, "population_n")
    assert info.value.field == "population_n"


def test_a_stiff_population_stops_within_its_budget(client):
    """The issue's request: 5000 shooters, tau_c 0.1 ms, Kp 1, 60 rounds at 300 rpm. Every
    row stops at its share of the budget, so the request ends (it used to pin the server
    for minutes), and says why rows are missing."""
    stiff = {"tau_c": 1e-4, "Kp_theta": 1.0, "rounds": 60, "rate_rpm": 300.0}
    t0 = time.perf_counter()
    status, out = client.json("/api/population", {"state": stiff, "population_n": S.MAX_POPULATION})
    elapsed = time.perf_counter() - t0
    assert status == 200, out
    answer = out.get("ok", out)
    assert elapsed < 120, elapsed  # a hang guard, not a timing claim: the budget is about 2-4 s of work
    if "ok" in out and answer["solved"] < answer["n"]:
        assert "step limit" in answer["note"]


def test_a_request_is_cancelled_when_its_client_goes(server, client, monkeypatch):
    started, cancelled = threading.Event(), threading.Event()
    real = S.population_view

    def slow(state, n, rel_sd, seed=1, work=None):
        started.set()
        for _ in range(400):  # about 20 s unless cancelled
            if work.cancel.is_set():
                cancelled.set()
                raise S.Cancelled()
            time.sleep(0.05)
        return real(state, n, rel_sd, seed, work)

    monkeypatch.setattr(S, "population_view", slow)
    monkeypatch.setitem(S.VIEWS, "population", lambda st, kv, work: S.population_view(st, 10, 0.1, work=work))
    body = json.dumps({"state": {}}).encode()
    s = socket.create_connection((client.host, client.port))
    s.sendall((f"POST /api/population HTTP/1.1\r\nHost: {client.host}:{client.port}\r\n"
               f"Content-Type: application/json\r\nContent-Length: {len(body)}\r\n\r\n").encode() + body)
    assert started.wait(10)
    s.close()  # the tab went away
    assert cancelled.wait(5)


def test_a_newer_request_of_the_same_page_supersedes_the_older(client, monkeypatch):
    started = threading.Event()
    real = S.VIEWS["population"]

    def slow(st, kv, work):
        started.set()
        for _ in range(400):
            work.check()
            time.sleep(0.05)
        return real(st, kv, work)

    monkeypatch.setitem(S.VIEWS, "population", slow)
    first = {}
    t = threading.Thread(target=lambda: first.update(out=client.json("/api/population", {"state": {}, "page": "tab1"})))
    t.start()
    assert started.wait(10)
    monkeypatch.setitem(S.VIEWS, "population", lambda st, kv, work: {"second": True})
    assert client.json("/api/population", {"state": {}, "page": "tab1"})[1] == {"ok": {"second": True}}
    t.join(10)
    assert first["out"][1].get("cancelled") is True


def test_the_server_stops_promptly_on_sigterm():
    """With a browser's keep-alive connection open (what made it take 1-4 s)."""
    import re
    import signal
    import subprocess
    import sys

    with subprocess.Popen([sys.executable, "-m", "shoulderfire", "explore", "--no-browser", "--port", "0"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as proc:
        line = proc.stdout.readline()
        port = int(re.search(r"127\.0\.0\.1:(\d+)", line).group(1))
        with socket.create_connection(("127.0.0.1", port)) as idle:
            idle.sendall(f"GET /api/schema HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n".encode())
            idle.recv(65536)  # answered; the connection stays open, as a browser keeps it
            t0 = time.perf_counter()
            proc.send_signal(signal.SIGTERM)
            proc.communicate(timeout=10)
            stop_s = time.perf_counter() - t0
    print(f"\nexplorer stop on SIGTERM with a keep-alive connection open: {stop_s:.2f} s")
    assert proc.returncode is not None and stop_s < 3  # a hang guard; the measured time is printed


def test_simulate_refuses_a_table_it_would_ignore(tmp_path, capsys):
    path = tmp_path / "b.toml"
    path.write_text("[budget]\naim_sd_mrad = 2.0\n")
    assert main(["simulate", "--config", str(path)]) == 2
    err = capsys.readouterr().err
    assert "[budget]" in err and "aim_sd_mrad" in err
    assert main(["simulate", "--aim-sd", "1"]) == 2
    assert "target" in capsys.readouterr().err


def test_simulate_aim_error_against_an_independent_quadrature():
    """P(at least one hit) with a shared aim error, for a rectangle: the shared shift
    integrated by Gauss-Hermite quadrature over scipy's normal CDFs (independent of the
    package's hit code)."""
    from scipy.stats import norm

    res = sf.simulate(sf.Params(), sf.Burst(rounds=5))
    target = sf.inputs.target.Target(width=0.4, height=0.6, dispersion_mrad=1.0)
    r, aim = 200.0, 1.0  # r = sigma / s = 1: 12 nodes per axis
    hits = res.hit_statistics(target, r, aim)
    pts = res.impact_points(r)
    s, g = 1e-3 * r * 1.0, 1e-3 * r * aim
    x, w = np.polynomial.hermite_e.hermegauss(80)
    w = w / w.sum()
    sh, sv = np.meshgrid(g * x, g * x, indexing="ij")
    ww = np.outer(w, w)

    def p(k):
        h, v = pts[k, 0] + sh, pts[k, 1] + sv
        return ((norm.cdf((0.2 - h) / s) - norm.cdf((-0.2 - h) / s)) *
                (norm.cdf((0.3 - v) / s) - norm.cdf((-0.3 - v) / s)))

    miss_all = np.prod([1 - p(k) for k in range(5)], axis=0)
    # The tensor Gauss-Hermite rule (12 nodes per axis at r = 1): metrics/hits.py states
    # 2.5e-6 for two shots (tests/metrics/test_hits.py); five shots give 1.6e-6 here.
    assert hits["any"] == pytest.approx(float((ww * (1 - miss_all)).sum()), abs=5e-6)
    tot = math.hypot(s, g)  # the per-shot marginals: the shift only widens each shot's normal
    first = ((norm.cdf((0.2 - pts[0, 0]) / tot) - norm.cdf((-0.2 - pts[0, 0]) / tot)) *
             (norm.cdf((0.3 - pts[0, 1]) / tot) - norm.cdf((-0.3 - pts[0, 1]) / tot)))
    assert hits["first"] == pytest.approx(first, abs=1e-12)


def test_the_mechanism_fields_are_refused_in_fixed_mode(client):
    """A field of the operating group in mode fixed would be ignored: the page says so instead."""
    status, out = client.json("/api/burst", {"state": {"m_c": 0.4}})
    # In the page's words (its `mode` control), not the command line's, beside the control moved.
    assert status == 200 and "`mode`" in out["error"] and "--mode" not in out["error"] and out["field"] == "m_c"
    view = _burst(client, {"mode": "automatic", "buffer": "H2", "rounds": 5})
    assert view["headline"]["rate_rpm"] == pytest.approx(878, abs=1)
    assert view["shown"]["m_c"] == BUFFERS["H2"].fields["m_c"]


@pytest.mark.parametrize("view, state, extra, field", [
    ("burst", {"mode": "automatic", "m_c": 5.0}, {}, "m_c"),
    ("burst", {"mode": "automatic", "k_s": -1.0}, {}, "k_s"),
    ("burst", {"mode": "automatic", "MA": 0.4}, {}, "m_c"),  # the carrier heavier than the weapon
    ("population", {"mode": "automatic", "m_c": 5.0}, {"population_n": 10}, "m_c"),
    ("tornado", {}, {"tornado_output": "cyclic_rate"}, "tornado_output"),
    ("tornado", {"mode": "automatic", "k_s": -1.0}, {"tornado_output": "cyclic_rate"}, "k_s"),
    ("burst", {"gas": "carbine"}, {}, "gas"),
    ("burst", {"buffer": "H2"}, {}, "buffer"),
    ("burst", {"mode": "automatic", "rate_rpm": 700.0}, {}, "rate_rpm"),
    ("burst", {"mode": "automatic", "pull_interval": 0.2}, {}, "pull_interval"),
])
def test_every_refusal_is_an_answer_naming_its_control(client, view, state, extra, field):
    """Values the core refuses, and controls the mode would ignore: a 200 with the error beside
    its control, never a 500 (and never in the command line's words)."""
    status, out = client.json(f"/api/{view}", {"state": state, **extra})
    assert status == 200, out
    assert out["field"] == field and out["error"] and "internal" not in out and "--" not in out["error"], out
    assert field in {c.key for c in S.CONTROLS_TABLE} | {k.key for k in S.REQUESTS[view]}


def test_the_gas_preset_is_the_apis():
    from shoulderfire.inputs.mechanism import GAS_SYSTEMS

    view = S.answer("burst", {"state": {"mode": "automatic", "gas": "carbine", "rounds": 5}})
    want = sf.simulate(burst=sf.Burst(rounds=5, group=sf.OperatingGroup.preset(gas="carbine")))
    assert view["shown"]["J_c"] == GAS_SYSTEMS["carbine"].fields["J_c"]
    assert view["headline"]["rate_rpm"] == want.cycle.cyclic_rate[0]
    assert "at 100 m" in view["headline"]["hit_context"] and "dispersion 1 mrad" in view["headline"]["hit_context"]


TIMINGS = {"automatic": {"mode": "automatic"}, "semi": {"mode": "semi"},
           "port": {"mode": "automatic", "lower": "carbine", "upper": "16-carbine"}, "fixed": {}}


def test_the_work_budget_prices_cycling_rows_at_their_cost():
    """A cycling step costs its price's step_cost fixed-rate ones (measured in docs/explore.md): the
    5,000 x 60 cycling population is refused up front, while the same fixed-rate one fits,
    and a cycling request's rows get a step limit that shares the budget at that price."""
    assert sorted(W.PRICES) == sorted(TIMINGS)
    for timing, state in TIMINGS.items():
        burst = S.build({**state, "rounds": S.MAX_ROUNDS}).burst
        assert W.shot_timing(burst) == timing
        if timing == "fixed":
            S.Work.max_steps(S.MAX_POPULATION, burst, "population_n")
            continue
        with pytest.raises(S.StateError, match="timed by the operating group") as e:
            S.Work.max_steps(S.MAX_POPULATION, burst, "population_n")
        assert e.value.field == "population_n"
        rows = W.PRICES[timing].rows_within(S.MAX_ROUNDS)
        limit = S.Work.max_steps(rows, burst, "population_n")
        assert limit * rows * W.PRICES[timing].step_cost <= W.STEP_BUDGET
        assert limit >= S.MAX_ROUNDS * W.PRICES[timing].steps_per_round


@pytest.mark.parametrize("timing", sorted(TIMINGS))
@pytest.mark.parametrize("model", ["planar", "spatial"])
def test_the_largest_request_the_budget_admits_solves_every_row(timing, model, monkeypatch):
    """At the admission boundary (the most shooters whose rounds fit), every row of a
    population gets the steps per round its timing is priced at: none stops at its limit.
    (1,000 automatic shooters of 40 rounds were admitted and none solved: each row's limit
    divided the budget by a cycling round's cost, 40 steps a round where it takes 55.)"""
    monkeypatch.setattr(W, "STEP_BUDGET", 2_000_000)  # the rule is scale-free: a small budget keeps this quick
    state = {**TIMINGS[timing], "model": model, "rounds": S.MAX_ROUNDS}
    n = W.PRICES[timing].rows_within(S.MAX_ROUNDS)
    out = S.population_view(state, n, 0.1)
    assert (out["solved"], out["note"]) == (n, "")
    with pytest.raises(S.StateError, match="fewer rounds or shooters"):
        S.population_view(state, n + 1, 0.1)
