"""Comparison metrics: error statistics, alignment, spectra, free-decay identification."""

from __future__ import annotations

import math

import numpy as np
import pytest

from harness.errors import KanewtError
from harness.results import Result
from harness.results.reference import load_reference
from harness.verify.channel_metrics import channel_metrics
from harness.verify.decay import damping_from_decay, envelope, envelope_at
from harness.verify.metrics import align, correlation, max_abs_error, mean_error, nrmse, rms, std_error
from harness.verify.spectra import dominant_frequency, spectral_peaks, welch_psd

DT = 0.01
T60 = np.arange(0.0, 60.0 + DT / 2, DT)  # a 60 s record at 100 Hz, like the free-decay references


def damped(t: np.ndarray, fn: float, zeta: float, amp: float = 2.0, phase: float = 0.3,
           offset: float = 0.0) -> np.ndarray:
    wn = 2 * math.pi * fn
    wd = wn * math.sqrt(1 - zeta**2)
    return amp * np.exp(-zeta * wn * t) * np.cos(wd * t + phase) + offset


def result(t: np.ndarray, **chans: np.ndarray) -> Result:
    return Result(t, chans, {n: "(m)" for n in chans}, {"backend": "test"})


# ---------------------------------------------------------------------- error statistics
class TestErrorStatistics:
    def test_constant_offset(self) -> None:
        ref = np.sin(np.linspace(0, 10, 1001))
        x = ref + 0.1
        assert mean_error(x, ref) == pytest.approx(0.1)
        assert std_error(x, ref) == pytest.approx(0.0, abs=1e-15)
        assert max_abs_error(x, ref) == pytest.approx(0.1)
        assert nrmse(x, ref, 4.0) == pytest.approx(0.1 / 4.0)
        assert correlation(x, ref) == pytest.approx(1.0)

    def test_known_values(self) -> None:
        ref = np.array([0.0, 1.0, 2.0, 3.0])
        x = np.array([0.0, 2.0, 2.0, 1.0])  # e = [0, 1, 0, -2]
        assert rms(x - ref) == pytest.approx(math.sqrt(5 / 4))
        assert nrmse(x, ref, 3.0) == pytest.approx(math.sqrt(5 / 4) / 3.0)
        assert max_abs_error(x, ref) == 2.0
        assert mean_error(x, ref) == pytest.approx(-0.25)
        assert std_error(x, ref) == pytest.approx(np.std([0, 1, 0, -2]))

    def test_correlation_of_phase_shift(self) -> None:
        t = np.arange(0, 10, 0.001)  # 10 whole periods of 1 Hz
        for phi in (0.0, 0.5, math.pi / 2, 2.0):
            r = correlation(np.sin(2 * math.pi * t + phi), np.sin(2 * math.pi * t))
            assert r == pytest.approx(math.cos(phi), abs=1e-9)
        assert math.isnan(correlation(np.ones(5), np.arange(5.0)))

    def test_bad_inputs(self) -> None:
        with pytest.raises(KanewtError, match="same length"):
            nrmse(np.zeros(3), np.zeros(4), 1.0)
        with pytest.raises(KanewtError, match="ref_range must be a positive"):
            nrmse(np.zeros(3), np.zeros(3), 0.0)
        with pytest.raises(KanewtError, match="non-finite"):
            mean_error(np.array([np.nan, 1.0]), np.zeros(2))


# ---------------------------------------------------------------------- alignment
class TestAlign:
    def test_common_grid_over_overlap(self) -> None:
        ta = np.arange(0.0, 10.0 + 1e-9, 0.005)
        tb = np.arange(2.0, 12.0 + 1e-9, 0.01)
        a = result(ta, X=3 * ta + 1, Y=ta**2, OnlyA=ta)
        b = result(tb, Y=tb**2, X=3 * tb + 1)
        ra, rb = align([a, b])
        assert ra.names == ["X", "Y"] and rb.names == ["X", "Y"]
        np.testing.assert_array_equal(ra.time, rb.time)
        assert ra.time[0] == pytest.approx(2.0) and ra.time[-1] == pytest.approx(10.0)
        assert ra.dt == pytest.approx(0.01)  # the coarser of the two
        np.testing.assert_array_equal(rb["Y"], b.window(2.0, 10.0)["Y"])  # same grid: exact samples
        np.testing.assert_allclose(ra["X"], 3 * ra.time + 1, atol=1e-12)  # linear: exact
        assert np.max(np.abs(ra["Y"] - ra.time**2)) <= 0.005**2 / 4 + 1e-12  # linear interp. error of t^2

    def test_explicit_dt_and_channels(self) -> None:
        t = np.linspace(0, 1, 101)
        a, b = align([result(t, X=t, Y=t), result(t, X=2 * t)], ["X"], dt=0.25)
        np.testing.assert_allclose(a.time, [0.0, 0.25, 0.5, 0.75, 1.0])
        np.testing.assert_allclose(b["X"], 2 * a.time)
        assert a.names == ["X"]

    def test_errors(self) -> None:
        t = np.linspace(0, 1, 11)
        a = result(t, X=t)
        b = Result(t, {"X": t}, {"X": "(deg)"}, {"backend": "kane_native"})
        with pytest.raises(KanewtError, match=r"units differ for channel X: \(m\) in result 0 \(test\) vs "
                                              r"\(deg\) in result 1 \(kane_native\)"):
            align([a, b])
        with pytest.raises(KanewtError, match=r"channel\(s\) Z missing in result 1"):
            align([result(t, Z=t, X=t), a], ["X", "Z"])
        with pytest.raises(KanewtError, match="do not overlap"):
            align([a, result(t + 5.0, X=t)])
        with pytest.raises(KanewtError, match="dt must be a positive"):
            align([a, a], dt=0.0)


# ---------------------------------------------------------------------- spectra
class TestSpectra:
    @pytest.mark.parametrize("f", [0.1, 0.324, 0.67, 1.08, 3.3, 7.77])
    def test_single_sinusoid_frequency_and_amplitude(self, f: float) -> None:
        x = 1.7 * np.cos(2 * math.pi * f * T60 + 1.1) + 0.4
        peaks = spectral_peaks(x, DT, n=3)
        assert len(peaks) == 1  # no side lobes reported
        assert abs(peaks[0].frequency / f - 1) < 1e-4  # requirement: 0.1 % in a 60 s record
        assert peaks[0].amplitude == pytest.approx(1.7, rel=1e-3)
        assert dominant_frequency(x, DT) == pytest.approx(peaks[0].frequency)

    def test_two_sinusoids(self) -> None:
        x = 0.5 * np.sin(2 * math.pi * 0.67 * T60) + 1.0 * np.cos(2 * math.pi * 0.32 * T60 + 0.2)
        peaks = spectral_peaks(x, DT, n=3)
        assert [round(p.frequency, 3) for p in peaks] == [0.32, 0.67]
        assert abs(peaks[0].frequency / 0.32 - 1) < 1e-3 and abs(peaks[1].frequency / 0.67 - 1) < 1e-3
        assert peaks[0].amplitude == pytest.approx(1.0, rel=1e-2)
        assert peaks[1].amplitude == pytest.approx(0.5, rel=1e-2)
        band = spectral_peaks(x, DT, n=1, fmin=0.5)
        assert abs(band[0].frequency / 0.67 - 1) < 1e-3
        assert spectral_peaks(x, DT, n=1, fmax=0.1) == []

    @pytest.mark.parametrize(("fn", "zeta"), [(0.7, 0.01), (0.3, 0.05)])
    def test_damped_sinusoid_peak_at_damped_frequency(self, fn: float, zeta: float) -> None:
        fd = fn * math.sqrt(1 - zeta**2)
        f = dominant_frequency(damped(T60, fn, zeta, offset=0.3), DT)
        assert abs(f / fd - 1) < 1e-3

    def test_constant_signal_has_no_peak(self) -> None:
        assert spectral_peaks(np.full(500, 2.0), DT) == []
        assert spectral_peaks(np.full(500, 11.4), DT) == []  # mean removal leaves only rounding noise
        with pytest.raises(KanewtError, match="no spectral peak"):
            dominant_frequency(np.full(500, 2.0), DT)

    def test_welch_parseval(self) -> None:
        x = 2.0 * np.sin(2 * math.pi * 1.5 * T60) + 5.0
        f, p = welch_psd(x, DT)
        assert f[np.argmax(p)] == pytest.approx(1.5, abs=f[1] - f[0])
        variance = np.sum(p) * (f[1] - f[0])
        assert variance == pytest.approx(2.0**2 / 2, rel=0.02)  # mean removed: only the sine's power


# ---------------------------------------------------------------------- free decay
class TestDecay:
    @pytest.mark.parametrize(("fn", "zeta", "offset"),
                             [(0.7, 0.01, 0.5), (0.3, 0.05, -1.2), (1.08, 0.02, 0.0)])
    def test_clean_decay(self, fn: float, zeta: float, offset: float) -> None:
        d = damping_from_decay(T60, damped(T60, fn, zeta, offset=offset))
        for est in (d.logdec, d.fit):
            assert est.frequency_hz == pytest.approx(fn, rel=1e-3)
            assert est.damped_frequency_hz == pytest.approx(fn * math.sqrt(1 - zeta**2), rel=1e-3)
            assert est.zeta == pytest.approx(zeta, rel=1e-3)
            assert est.log_decrement == pytest.approx(2 * math.pi * zeta / math.sqrt(1 - zeta**2), rel=1e-3)
        assert d.offset == pytest.approx(offset, abs=1e-9)
        assert d.amplitude == pytest.approx(2.0, rel=1e-6) and d.phase == pytest.approx(0.3, abs=1e-6)
        assert d.r_squared > 1 - 1e-12
        assert d.n_extrema >= 2 * 0.3 * 60 - 2

    def test_noisy_decay(self) -> None:
        rng = np.random.default_rng(1)
        x = damped(T60, 0.5, 0.02) + 0.002 * rng.standard_normal(T60.size)
        d = damping_from_decay(T60, x)
        assert d.fit.frequency_hz == pytest.approx(0.5, rel=1e-3)
        assert d.fit.zeta == pytest.approx(0.02, rel=2e-2)
        assert 0.99 < d.r_squared < 1.0

    def test_multi_mode_decay_with_band(self) -> None:
        x = (damped(T60, 0.32, 0.01, amp=1.0) + damped(T60, 0.70, 0.005, amp=0.8)
             + damped(T60, 1.08, 0.005, amp=0.3, offset=0.2))
        assert damping_from_decay(T60, x).r_squared < 0.9  # one damped sinusoid does not fit
        modes = [((0.2, 0.45), 0.32, 0.01), ((0.5, 0.9), 0.70, 0.005), ((0.9, 1.3), 1.08, 0.005)]
        for band, fn, zeta in modes:
            d = damping_from_decay(T60, x, band=band)
            assert d.fit.frequency_hz == pytest.approx(fn, rel=1e-3)
            assert d.logdec.frequency_hz == pytest.approx(fn, rel=1e-3)
            assert d.fit.zeta == pytest.approx(zeta, rel=0.05)
            assert d.logdec.zeta == pytest.approx(zeta, rel=0.05)
            assert d.t0 >= 3 / band[0]

    def test_not_enough_cycles(self) -> None:
        t = np.arange(0, 1.2, 0.01)
        with pytest.raises(KanewtError, match="too few oscillations"):
            damping_from_decay(t, np.cos(2 * math.pi * 1.0 * t))

    @pytest.mark.parametrize(("fn", "zeta"), [(0.7, 0.01), (0.3, 0.05)])
    def test_envelope(self, fn: float, zeta: float) -> None:
        x = damped(T60, fn, zeta, amp=1.5, offset=0.8)
        true = 1.5 * np.exp(-zeta * 2 * math.pi * fn * T60)
        bias = (math.pi * zeta) ** 2 / 8
        env = envelope(T60, x)
        assert env.shape == T60.shape
        assert np.max(np.abs(env / true - 1)) < bias + 1e-3
        val = envelope_at(T60, x, 30.0)
        assert isinstance(val, float)
        assert val == pytest.approx(1.5 * math.exp(-zeta * 2 * math.pi * fn * 30.0), rel=bias + 1e-3)


# ---------------------------------------------------------------------- channel_metrics
class TestChannelMetrics:
    def test_synthetic(self) -> None:
        t = np.arange(0.0, 100.0 + DT / 2, DT)
        ref = result(t, OoPDefl1=np.sin(2 * math.pi * 0.5 * t) + 2.0 * (t < 1.0))  # start-up bump
        sim = result(t, OoPDefl1=1.02 * np.sin(2 * math.pi * 0.505 * t))
        m = channel_metrics(sim, ref, "OoPDefl1", window=(50.0, 100.0))
        x, r = sim.window(50.0, 100.0)["OoPDefl1"], ref.window(50.0, 100.0)["OoPDefl1"]
        assert m["ref_range"] == pytest.approx(4.0, rel=1e-6)  # whole record (3 - (-1)), not the window
        assert m["nrmse"] == pytest.approx(np.sqrt(np.mean((x - r) ** 2)) / m["ref_range"], rel=1e-12)
        assert m["max_abs_error"] == pytest.approx(np.max(np.abs(x - r)))
        assert m["mean_error"] == pytest.approx(np.mean(x - r))
        assert m["std_error"] == pytest.approx(np.std(x - r))
        assert m["correlation"] == pytest.approx(np.corrcoef(x, r)[0, 1], abs=1e-12)
        assert m["peak_freq_hz"] == pytest.approx(0.505, rel=1e-4)
        assert m["ref_peak_freq_hz"] == pytest.approx(0.5, rel=1e-4)
        assert m["peak_freq_rel_error"] == pytest.approx(0.01, abs=2e-4)
        assert m["t_start"] == pytest.approx(50.0) and m["t_end"] == pytest.approx(100.0)
        assert m["n_samples"] == 5001 and m["units"] == "(m)"

    def test_reference_against_itself(self) -> None:
        ref = load_reference("free_decay_parked")
        m = channel_metrics(ref, ref, "TTDspFA")
        assert m["nrmse"] == 0.0 and m["max_abs_error"] == 0.0 and m["correlation"] == pytest.approx(1.0)
        assert m["peak_freq_rel_error"] == 0.0
        assert 0.25 < m["peak_freq_hz"] < 0.4  # NREL 5MW first tower fore-aft mode, ~0.32 Hz

    def test_constant_reference_channel(self) -> None:
        t = np.arange(0.0, 1.0, DT)
        ref = result(t, NacYaw=np.zeros_like(t))
        assert channel_metrics(ref, ref, "NacYaw")["nrmse"] == 0.0
        assert channel_metrics(result(t, NacYaw=t), ref, "NacYaw")["nrmse"] == math.inf
