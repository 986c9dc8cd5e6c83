"""Result type, OpenFAST text (.out) and binary (.outb) files."""

from __future__ import annotations

import gzip
import json
import re
import struct
from pathlib import Path

import numpy as np
import pytest

from harness.errors import ChannelError, KanewtError, OutFileError
from harness.paths import SHARED_DIR
from harness.results import Result, load_result, read_out, read_outb, write_out, write_outb
from harness.results.outb import channel_scaling, quantisation_bound

SHARED = SHARED_DIR / "reference" / "openfast"
SHARED_OUTS = sorted(SHARED.glob("*/*.out")) if SHARED.is_dir() else []


def make_result(n: int = 201, dt: float = 0.01, seed: int = 0) -> Result:
    """A result whose channels span many magnitudes and signs (and one constant channel)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    chans = {
        "OoPDefl1": 2.0 * np.exp(-0.1 * t) * np.cos(2 * np.pi * 0.7 * t),
        "RotSpeed": 12.1 + 0.01 * np.sin(t),
        "RootMyc1": 1.0e4 * rng.standard_normal(n),
        "TinyQ": 1.0e-9 * rng.standard_normal(n),
        "Const": np.full(n, 11.4),
        "Huge": 3.0e25 * (1 + rng.random(n)),
    }
    units = {"OoPDefl1": "(m)", "RotSpeed": "(rpm)", "RootMyc1": "(kN-m)", "TinyQ": "m", "Const": "(m/s)",
             "Huge": "(N)"}
    meta = {"backend": "kane_native", "case": "unit_test", "spec_hash": "abc123", "wall_time_s": 1.25,
            "nested": {"dofs": ["Q_TFA1", "Q_B1F1"], "ok": True}}
    return Result(t, chans, units, meta)


def data_lines(path: Path) -> list[str]:
    lines = path.read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.split() and ln.split()[0] == "Time")
    return lines[k + 2:]


# ---------------------------------------------------------------------- Result
class TestResult:
    def test_units_normalised_and_access(self) -> None:
        r = make_result()
        assert r.units["TinyQ"] == "(m)"
        assert Result(np.arange(2.0), {"a": np.zeros(2)}, {"a": "[kN-m]"}).units["a"] == "(kN-m)"
        assert r.unit("Time") == "(s)"
        assert r.names[:2] == ["OoPDefl1", "RotSpeed"]
        assert r["Time"] is r.time
        assert "RotSpeed" in r and "Nope" not in r
        assert len(r) == 201
        assert r.dt == pytest.approx(0.01)

    def test_missing_channel_suggests(self) -> None:
        r = make_result()
        with pytest.raises(ChannelError, match="did you mean RotSpeed"):
            r["RotSpeeed"]
        with pytest.raises(KeyError):
            r["RotSpeeed"]

    def test_validation(self) -> None:
        t = np.arange(5.0)
        with pytest.raises(KanewtError, match="shape"):
            Result(t, {"a": np.zeros(4)}, {"a": "(m)"})
        with pytest.raises(KanewtError, match="strictly increasing"):
            Result(np.array([0.0, 1.0, 1.0]), {"a": np.zeros(3)}, {"a": "(m)"})
        with pytest.raises(KanewtError, match="no unit"):
            Result(t, {"a": np.zeros(5)}, {})
        with pytest.raises(KanewtError, match="Time"):
            Result(t, {"Time": t}, {"Time": "(s)"})

    def test_window_inclusive_and_copies(self) -> None:
        r = make_result()
        w = r.window(0.5, 1.0)
        assert w.time[0] == pytest.approx(0.5) and w.time[-1] == pytest.approx(1.0)
        assert w.n_samples == 51
        w.channels["OoPDefl1"][0] = 99.0
        assert r["OoPDefl1"][50] != 99.0
        with pytest.raises(KanewtError, match="no samples"):
            r.window(5.0, 6.0)
        with pytest.raises(KanewtError, match="before its start"):
            r.window(1.0, 0.5)

    def test_select_order(self) -> None:
        r = make_result().select(["RotSpeed", "OoPDefl1"])
        assert r.names == ["RotSpeed", "OoPDefl1"]
        assert r.units == {"RotSpeed": "(rpm)", "OoPDefl1": "(m)"}
        with pytest.raises(ChannelError):
            make_result().select(["Nope"])

    def test_resample_linear_exact(self) -> None:
        t = np.linspace(0.0, 10.0, 11)
        r = Result(t, {"lin": 3.0 * t - 1.0, "sq": t**2}, {"lin": "(m)", "sq": "(m)"})
        grid = np.array([0.25, 2.5, 9.75])
        out = r.resample(grid)
        np.testing.assert_allclose(out["lin"], 3.0 * grid - 1.0, rtol=0, atol=1e-13)
        # linear interpolation of t^2 between 2 and 3 at 2.5: (4 + 9) / 2
        assert out["sq"][1] == pytest.approx(6.5)
        with pytest.raises(KanewtError, match="outside the record"):
            r.resample(np.array([-0.1, 1.0]))


# ---------------------------------------------------------------------- .out writing / reading
class TestOutRoundTrip:
    def test_layout_and_format(self, tmp_path: Path) -> None:
        r = make_result()
        p = write_out(r, tmp_path / "r.out")
        lines = p.read_text().splitlines()
        assert lines[0] == ""
        assert lines[1].startswith("Predictions were generated on ") and "using kanewt" in lines[1]
        assert lines[2].startswith("kanewt-metadata: {")
        assert lines[3] == "" and lines[5] == ""
        assert lines[4].startswith("Description: ")
        assert lines[6].split("\t") == ["Time", *r.names]
        assert lines[7].split("\t") == ["(s)", "(m)", "(rpm)", "(kN-m)", "(m)", "(m/s)", "(N)"]
        fields = lines[8].split("\t")
        assert len(fields) == 7
        es15 = re.compile(r"^ [ -][0-9]\.[0-9]{7}E[+-][0-9]{2}$")
        assert all(len(f) == 15 and es15.match(f) for f in fields), fields
        assert fields[0] == "  0.0000000E+00"
        assert fields[2] == "  1.2100000E+01"  # RotSpeed at t = 0

    def test_round_trip(self, tmp_path: Path) -> None:
        r = make_result()
        back = read_out(write_out(r, tmp_path / "r.out"))
        assert back.names == r.names
        assert back.units == r.units
        np.testing.assert_allclose(back.time, r.time, rtol=5e-8, atol=0)
        for n in r.names:  # ES15.7E2 keeps 8 significant digits: relative error <= 5e-8
            np.testing.assert_allclose(back[n], r[n], rtol=5.0000001e-8, atol=0, err_msg=n)
        meta = {k: v for k, v in back.metadata.items() if k != "source"}
        assert meta == r.metadata
        assert back.metadata["source"]["format"] == "out"

    def test_independent_loadtxt_parser(self, tmp_path: Path) -> None:
        r = make_result()
        p = write_out(r, tmp_path / "r.out")
        raw = p.read_text().splitlines()
        skip = next(i for i, ln in enumerate(raw) if ln.startswith("Time")) + 2
        assert skip == 8  # names on line 7, units on line 8, like OpenFAST
        table = np.loadtxt(p, skiprows=skip, delimiter="\t")
        assert table.shape == (r.n_samples, 1 + len(r.names))
        names = raw[skip - 2].split("\t")
        for j, n in enumerate(names[1:], start=1):
            np.testing.assert_allclose(table[:, j], r[n], rtol=5.0000001e-8, atol=0)
        # a plain split-based parser agrees too
        first = [float(v) for v in raw[skip].split()]
        assert first == list(table[0])

    def test_gzip(self, tmp_path: Path) -> None:
        r = make_result()
        p = write_out(r, tmp_path / "r.out.gz")
        assert gzip.decompress(p.read_bytes()).startswith(b"\nPredictions")
        back = load_result(p)
        np.testing.assert_allclose(back["RootMyc1"], r["RootMyc1"], rtol=5.0000001e-8)

    def test_refuses_nonfinite_and_keeps_old_file(self, tmp_path: Path) -> None:
        r = make_result()
        p = write_out(r, tmp_path / "r.out")
        before = p.read_bytes()
        r.channels["RotSpeed"][7] = np.nan
        with pytest.raises(OutFileError, match=r"'RotSpeed' is nan at t = 0\.07"):
            write_out(r, p)
        assert p.read_bytes() == before
        assert [q.name for q in tmp_path.iterdir()] == ["r.out"]  # no temp file left behind
        write_out(r, p, allow_nonfinite=True)
        back = read_out(p)
        assert np.isnan(back["RotSpeed"][7]) and np.isfinite(back["RotSpeed"][6])

    def test_unwritable_path(self, tmp_path: Path) -> None:
        with pytest.raises(OutFileError, match=r"x\.out: cannot write"):
            write_out(make_result(n=3), tmp_path / "no_such_dir" / "x.out")
        with pytest.raises(OutFileError, match=r"x\.outb: cannot write"):
            write_outb(make_result(n=3), tmp_path / "no_such_dir" / "x.outb")

    def test_rejects_whitespace_in_names(self, tmp_path: Path) -> None:
        r = Result(np.arange(3.0), {"bad name": np.zeros(3)}, {"bad name": "(m)"})
        with pytest.raises(OutFileError, match="whitespace"):
            write_out(r, tmp_path / "x.out")


# ---------------------------------------------------------------------- .out errors
GOOD = "\n hdr\n\nTime\tA\tB\n(s)\t(m)\t(deg)\n 0.0\t1.0\t2.0\n 0.1\t1.5\t2.5\n"


def write_text(tmp_path: Path, text: str, name: str = "bad.out") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


class TestOutErrors:
    def test_minimal_file_any_header(self, tmp_path: Path) -> None:
        r = read_out(write_text(tmp_path, GOOD))
        assert r.names == ["A", "B"] and r.units == {"A": "(m)", "B": "(deg)"}
        np.testing.assert_array_equal(r["B"], [2.0, 2.5])
        # whitespace-separated, CRLF, more header lines, F-format time
        alt = "x\r\ny\r\nz\r\nTime  A  B\r\n(s) (m) (deg)\r\n    0.0000   1.0E+00  2\r\n\r\n"
        r2 = read_out(write_text(tmp_path, alt, "alt.out"))
        np.testing.assert_array_equal(r2.matrix(), [[1.0, 2.0]])

    def test_missing_file(self, tmp_path: Path) -> None:
        with pytest.raises(OutFileError, match=r"nope\.out: no such file"):
            read_out(tmp_path / "nope.out")

    def test_no_time_row(self, tmp_path: Path) -> None:
        p = write_text(tmp_path, "header\nA\tB\n(m)\t(m)\n1 2\n")
        with pytest.raises(OutFileError, match=r"bad\.out: no header row starting with 'Time'"):
            read_out(p)

    def test_units_row_missing(self, tmp_path: Path) -> None:
        p = write_text(tmp_path, "\nTime\tA\n0.0\t1.0\n")
        with pytest.raises(OutFileError, match=r"bad\.out:3: expected the units row"):
            read_out(p)

    def test_units_wrong_count(self, tmp_path: Path) -> None:
        p = write_text(tmp_path, GOOD.replace("(s)\t(m)\t(deg)", "(s)\t(m)"))
        with pytest.raises(OutFileError, match=r"bad\.out:5: expected 3 units .*found 2"):
            read_out(p)

    def test_wrong_column_count(self, tmp_path: Path) -> None:
        p = write_text(tmp_path, GOOD + " 0.2\t1.7\n")
        with pytest.raises(OutFileError, match=r"bad\.out:8: expected 3 values .*found 2"):
            read_out(p)

    def test_non_numeric(self, tmp_path: Path) -> None:
        p = write_text(tmp_path, GOOD.replace("2.5", "*******"))
        with pytest.raises(OutFileError, match=r"bad\.out:7: expected a number for channel 'B', found '\*+'"):
            read_out(p)

    def test_time_not_increasing(self, tmp_path: Path) -> None:
        p = write_text(tmp_path, GOOD + " 0.1\t1.7\t2.7\n")
        with pytest.raises(OutFileError, match=r"bad\.out:8: expected strictly increasing"):
            read_out(p)

    def test_no_data(self, tmp_path: Path) -> None:
        p = write_text(tmp_path, "\nTime\tA\n(s)\t(m)\n")
        with pytest.raises(OutFileError, match=r"bad\.out:4: no data rows"):
            read_out(p)

    def test_bad_metadata_json(self, tmp_path: Path) -> None:
        p = write_text(tmp_path, "\nkanewt-metadata: {oops\n" + GOOD)
        with pytest.raises(OutFileError, match=r"bad\.out:2: invalid JSON"):
            read_out(p)

    def test_load_result_unknown_suffix(self, tmp_path: Path) -> None:
        with pytest.raises(OutFileError, match="unknown result file type"):
            load_result(tmp_path / "x.csv")


# ---------------------------------------------------------------------- shared OpenFAST files
@pytest.mark.skipif(not SHARED_OUTS, reason="../shared/reference/openfast not available")
class TestSharedOpenFAST:
    @pytest.mark.parametrize("path", SHARED_OUTS, ids=lambda p: p.stem)
    def test_reads_and_matches_plain_parser(self, path: Path) -> None:
        r = read_out(path)
        lines = path.read_text().splitlines()
        assert lines[6].startswith("Time\t")
        names = lines[6].split("\t")
        table = np.loadtxt(path, skiprows=8)
        assert r.names == names[1:]
        assert r.n_samples == table.shape[0]
        np.testing.assert_array_equal(r.time, table[:, 0])
        np.testing.assert_array_equal(r.matrix(), table[:, 1:])
        assert r.time[0] == 0.0 and r.dt == pytest.approx(0.01)
        assert r.units["RotSpeed"] == "(rpm)" and r.units["RootMyc1"] == "(kN-m)"
        assert r.units["Q_TFA1"] == "(m)" and r.units["QD_GeAz"] == "(rad/s)"
        assert r.metadata["description"] == f"NREL 5MW land-based; case {path.stem}"

    def test_initial_conditions(self) -> None:
        r = read_out(SHARED / "free_decay_parked" / "free_decay_parked.out")
        assert r["OoPDefl1"][0] == 2.0 and r["IPDefl1"][0] == 0.5
        assert r["TTDspFA"][0] == 0.5 and r["TTDspSS"][0] == 0.30000001  # as printed by OpenFAST
        assert r.time[-1] == 60.0

    def test_big_file_reads_whole(self) -> None:
        """The 10001 x 147 rated_steady.out reads completely: every row and channel, the time column at
        the 0.01 s output step to the last sample (its read time is a benchmark:
        benchmarks/test_bench_results_io.py)."""
        path = SHARED / "rated_steady" / "rated_steady.out"
        r = read_out(path)
        assert r.matrix().shape == (10001, 147)
        assert r.time[-1] == pytest.approx(100.0) and np.allclose(np.diff(r.time), 0.01)
        assert np.isfinite(r.matrix()).all()


# ---------------------------------------------------------------------- .outb
class TestOutb:
    @pytest.mark.parametrize("fmt", [1, 2, 3, 4])
    def test_round_trip(self, tmp_path: Path, fmt: int) -> None:
        r = make_result()
        p = write_outb(r, tmp_path / f"r{fmt}.outb", fmt=fmt)
        assert struct.unpack("<h", p.read_bytes()[:2])[0] == fmt
        back = read_outb(p)
        assert back.names == r.names and back.units == r.units
        assert {k: v for k, v in back.metadata.items() if k != "source"} == r.metadata
        assert back.metadata["source"]["file_fmt_id"] == fmt
        data, got = r.matrix(), back.matrix()
        if fmt == 3:
            np.testing.assert_array_equal(got, data)
            np.testing.assert_allclose(back.time, r.time, rtol=0, atol=1e-12)
            return
        err = np.abs(got - data).max(axis=0)
        bound = quantisation_bound(data)
        assert np.all(err <= bound), dict(zip(r.names, err / bound, strict=True))
        # well-conditioned channels: within half an int16 step of their range
        span = data.max(axis=0) - data.min(axis=0)
        ok = (span > 0) & (np.abs(data).max(axis=0) < 100 * span)
        assert ok.sum() >= 3
        assert np.all(err[ok] <= 0.5 * span[ok] / 65535 * (1 + 1e-5))
        assert np.all(err[ok] > 0)  # compression does lose information
        if fmt == 1:  # packed time: half a step of (tmax - tmin) / 131071
            assert np.max(np.abs(back.time - r.time)) <= 0.5 * (r.time[-1] - r.time[0]) / 131071 * 1.0001
        else:
            np.testing.assert_allclose(back.time, r.time, rtol=0, atol=1e-12)

    def test_scaling_matches_openfast_formula(self) -> None:
        x = np.column_stack([np.linspace(-2.0, 6.0, 9), np.full(9, 3.0)])
        scl, off = channel_scaling(x)
        assert scl.dtype == np.float32 and off.dtype == np.float32
        assert scl[0] == np.float32(65535.0 / 8.0)
        assert off[0] == np.float32(-32768.0 - np.float32(65535.0 / 8.0) * np.float32(-2.0))
        assert scl[1] == np.float32(65535.0 / np.sqrt(np.finfo(np.float32).eps))

    def test_long_names_need_fmt4(self, tmp_path: Path) -> None:
        name = "AVeryLongChannelName"
        r = Result(np.arange(4) * 0.5, {name: np.arange(4.0)}, {name: "(m)"})
        with pytest.raises(OutFileError, match="longer than 10 characters; use fmt=4"):
            write_outb(r, tmp_path / "x.outb", fmt=2)
        back = read_outb(write_outb(r, tmp_path / "x.outb", fmt=4))
        assert back.names == ["AVeryLongChannelName"]
        np.testing.assert_allclose(back["AVeryLongChannelName"], np.arange(4.0), atol=3 / 65535 * 0.5 + 1e-9)

    def test_nonuniform_time_needs_fmt1(self, tmp_path: Path) -> None:
        t = np.array([0.0, 0.1, 0.3, 0.35])
        r = Result(t, {"A": np.sin(t)}, {"A": "(m)"})
        with pytest.raises(OutFileError, match="not uniform"):
            write_outb(r, tmp_path / "x.outb", fmt=3)
        back = read_outb(write_outb(r, tmp_path / "x.outb", fmt=1))
        assert np.max(np.abs(back.time - t)) <= 0.5 * 0.35 / 131071 * 1.0001

    def test_nonfinite(self, tmp_path: Path) -> None:
        r = make_result(n=10)
        r.channels["OoPDefl1"][3] = np.inf
        with pytest.raises(OutFileError, match="cannot store non-finite"):
            write_outb(r, tmp_path / "x.outb", fmt=2)
        with pytest.raises(OutFileError, match="allow_nonfinite"):
            write_outb(r, tmp_path / "x.outb", fmt=3)
        back = read_outb(write_outb(r, tmp_path / "x.outb", fmt=3, allow_nonfinite=True))
        assert back["OoPDefl1"][3] == np.inf


def handmade_outb(fmt: int) -> bytes:
    """Build an .outb byte by byte from the NWTC_IO WrBinFAST layout (independent of the writer)."""
    names, units = ["Time", "RotSpeed", "OoPDefl1"], ["(s)", "(rpm)", "(m)"]
    len_name = 12 if fmt == 4 else 10
    scl = np.array([100.0, 0.5], dtype="<f4")
    off = np.array([-1200.0, 10.0], dtype="<f4")
    packed = np.array([[10, -4], [20, 0], [-30, 32767]], dtype="<i2")  # 3 steps x 2 channels
    b = struct.pack("<h", fmt)
    if fmt == 4:
        b += struct.pack("<h", len_name)
    b += struct.pack("<ii", 2, 3)
    b += struct.pack("<dd", 100.0, -65536.0) if fmt == 1 else struct.pack("<dd", 5.0, 0.25)
    if fmt != 3:
        b += scl.tobytes() + off.tobytes()
    desc = b"Predictions were generated by hand"
    b += struct.pack("<i", len(desc)) + desc
    b += b"".join(n.encode().ljust(len_name) for n in names)
    b += b"".join(u.encode().ljust(len_name) for u in units)
    if fmt == 1:
        b += np.array([-65536, -65511, -65486], dtype="<i4").tobytes()  # t = (p - off) / scl
    if fmt == 3:
        b += np.array([[12.0, -1.5], [12.25, 0.0], [11.75, 1.0e-3]], dtype="<f8").tobytes()
    else:
        b += packed.tobytes()
    return b


class TestOutbHandmade:
    @pytest.mark.parametrize("fmt", [1, 2, 4])
    def test_decodes_compressed(self, tmp_path: Path, fmt: int) -> None:
        p = tmp_path / "h.outb"
        p.write_bytes(handmade_outb(fmt))
        r = read_outb(p)
        assert r.names == ["RotSpeed", "OoPDefl1"] and r.units == {"RotSpeed": "(rpm)", "OoPDefl1": "(m)"}
        # x = (int - ColOff) / ColScl
        np.testing.assert_allclose(r["RotSpeed"], [(10 + 1200) / 100, (20 + 1200) / 100, (-30 + 1200) / 100])
        np.testing.assert_allclose(r["OoPDefl1"], [(-4 - 10) / 0.5, (0 - 10) / 0.5, (32767 - 10) / 0.5])
        expected_t = [0.0, 0.25, 0.5] if fmt == 1 else [5.0, 5.25, 5.5]
        np.testing.assert_allclose(r.time, expected_t, rtol=0, atol=1e-12)
        desc = "Predictions were generated by hand"
        assert r.metadata == {"description": desc, "source": {
            "path": str(p), "format": "outb", "file_fmt_id": fmt, "description": desc}}

    def test_decodes_uncompressed(self, tmp_path: Path) -> None:
        p = tmp_path / "h.outb"
        p.write_bytes(handmade_outb(3))
        r = read_outb(p)
        np.testing.assert_array_equal(r["RotSpeed"], [12.0, 12.25, 11.75])
        np.testing.assert_array_equal(r["OoPDefl1"], [-1.5, 0.0, 1.0e-3])

    def test_truncated_and_bad_id(self, tmp_path: Path) -> None:
        p = tmp_path / "h.outb"
        p.write_bytes(handmade_outb(2)[:-3])
        with pytest.raises(OutFileError, match=r"h\.outb: truncated at byte \d+: expected 12 bytes of chan"):
            read_outb(p)
        p.write_bytes(handmade_outb(2) + b"\0\0")
        with pytest.raises(OutFileError, match="2 unexpected bytes"):
            read_outb(p)
        p.write_bytes(struct.pack("<h", 7) + handmade_outb(2)[2:])
        with pytest.raises(OutFileError, match="expected FileFmtID 1, 2, 3 or 4.*found 7"):
            read_outb(p)
        with pytest.raises(OutFileError, match="no such file"):
            read_outb(tmp_path / "missing.outb")

    def test_load_result_dispatch(self, tmp_path: Path) -> None:
        p = tmp_path / "h.outb"
        p.write_bytes(handmade_outb(3))
        assert load_result(p).names == ["RotSpeed", "OoPDefl1"]
        q = write_out(load_result(p), tmp_path / "h.out")
        meta = json.loads(q.read_text().splitlines()[2].split(":", 1)[1])
        assert meta == {"description": "Predictions were generated by hand"}
        assert load_result(q).names == ["RotSpeed", "OoPDefl1"]
