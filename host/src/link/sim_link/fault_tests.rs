//! Tests of the burst errors and outages of the simulated line.

use super::tests::run_faulty;
use super::*;

/// 1 Mbaud, no latency: a byte takes 10 us on the wire.
fn fast_line(faults: FaultConfig) -> LineConfig {
    LineConfig {
        baud: 1_000_000,
        latency_us: 0,
        tx_queue_bytes: None,
        faults,
    }
}

/// Writes `n` bytes host -> MCU one at a time, one every `every_us` from t = 0, and reads each
/// one back after its line time; returns per byte whether it arrived, and the stats.
fn byte_by_byte(cfg: SimLinkConfig, n: usize, every_us: u64) -> (Vec<bool>, LineStats) {
    let mut l = SimLink::new(cfg).unwrap();
    let mut arrived = Vec::with_capacity(n);
    let mut buf = [0u8; 4];
    for k in 0..n as u64 {
        l.advance(k * every_us);
        l.host().write(&[(k % 251) as u8]).unwrap();
        l.advance(k * every_us + 10);
        arrived.push(l.mcu().read(&mut buf).unwrap() == 1);
    }
    (arrived, l.stats(Direction::HostToMcu))
}

/// Lengths of the runs of `false` in `arrived`.
fn loss_runs(arrived: &[bool]) -> Vec<usize> {
    let mut runs = Vec::new();
    let mut run = 0;
    for &a in arrived {
        if a {
            if run > 0 {
                runs.push(run);
            }
            run = 0;
        } else {
            run += 1;
        }
    }
    if run > 0 {
        runs.push(run);
    }
    runs
}

fn bursts(enter: f64, mean_length: f64, drop: f64, flip: f64) -> FaultConfig {
    FaultConfig {
        burst: Some(BurstConfig {
            enter_probability: enter,
            mean_length_bytes: mean_length,
            drop_probability: drop,
            bit_flip_probability: flip,
        }),
        ..FaultConfig::NONE
    }
}

#[test]
fn burst_lengths_are_geometric_with_the_configured_mean() {
    let (q, mean_len) = (0.005, 20.0);
    let n = 200_000;
    let cfg = SimLinkConfig::symmetric(fast_line(bursts(q, mean_len, 1.0, 0.0)), 9);
    let (arrived, s) = byte_by_byte(cfg, n, 20);
    let runs = loss_runs(&arrived);
    // Every byte of a burst is lost and bursts are separated by at least one byte: each loss run
    // is one burst, and the counters agree with what arrived.
    assert_eq!(runs.len() as u64, s.bursts, "{s:?}");
    assert_eq!(runs.iter().sum::<usize>() as u64, s.bytes_in_bursts);
    assert_eq!(s.bytes_dropped_in_burst, s.bytes_in_bursts);
    assert_eq!(s.bytes_delivered + s.bytes_dropped(), n as u64);
    // Bursts: n / (L + 1/q) = 909 expected; geometric lengths of mean 20, sd sqrt(L (L - 1)) =
    // 19.5, so the mean of ~900 is within 5 standard errors (3.2 bytes) of 20.
    let count = runs.len() as f64;
    let expected_count = n as f64 / (mean_len + 1.0 / q);
    assert!(
        (count - expected_count).abs() < 5.0 * expected_count.sqrt(),
        "{count} bursts, {expected_count} expected"
    );
    let mean = runs.iter().sum::<usize>() as f64 / count;
    let sd = (mean_len * (mean_len - 1.0)).sqrt();
    assert!(
        (mean - mean_len).abs() < 5.0 * sd / count.sqrt(),
        "mean burst {mean} bytes, {mean_len} configured"
    );
    // Geometric, not fixed: P(length 1) = 1 / L.
    let ones = runs.iter().filter(|&&r| r == 1).count() as f64;
    let p1 = 1.0 / mean_len;
    assert!(
        (ones - count * p1).abs() < 5.0 * (count * p1 * (1.0 - p1)).sqrt(),
        "{ones} bursts of one byte among {count}"
    );
    // Another mean length gives other bursts: the chain follows its configuration.
    let cfg = SimLinkConfig::symmetric(fast_line(bursts(q, 5.0, 1.0, 0.0)), 9);
    let runs5 = loss_runs(&byte_by_byte(cfg, n, 20).0);
    let mean5 = runs5.iter().sum::<usize>() as f64 / runs5.len() as f64;
    assert!(
        (mean5 - 5.0).abs() < 0.5,
        "mean burst {mean5} bytes, 5 configured"
    );
}

#[test]
fn bit_flips_inside_bursts_corrupt_only_burst_bytes_at_their_rate() {
    let n = 100_000;
    let (got, s) = run_faulty(bursts(0.002, 10.0, 0.0, 0.5), 3, n);
    assert_eq!(got.len(), n);
    // A byte in a burst keeps all 8 bits with probability 0.5^8.
    let expected = s.bytes_in_bursts as f64 * (1.0 - 0.5f64.powi(8));
    let corrupted = s.bytes_corrupted as f64;
    assert!(s.bytes_in_bursts > 1000, "{s:?}");
    assert!(corrupted <= s.bytes_in_bursts as f64, "{s:?}");
    assert!(
        (corrupted - expected).abs() < 5.0 * expected.sqrt(),
        "{s:?}"
    );
    assert_eq!(s.bytes_dropped(), 0);
}

#[test]
fn bursts_and_outages_leave_the_independent_faults_of_other_bytes_as_they_were() {
    let base = FaultConfig {
        drop_probability: 0.05,
        bit_flip_probability: 0.002,
        burst: None,
    };
    // Bursts that do nothing to the bytes: the independent faults are drawn exactly as before.
    let quiet = FaultConfig {
        burst: bursts(0.01, 8.0, 0.0, 0.0).burst,
        ..base
    };
    let a = run_faulty(base, 42, 20_000);
    let b = run_faulty(quiet, 42, 20_000);
    assert_eq!(a.0, b.0);
    assert!(b.1.bursts > 0);
    // An outage: the bytes outside it are the same bytes with the same faults.
    let mut cfg = SimLinkConfig::symmetric(fast_line(base), 42);
    let (plain, _) = byte_by_byte(cfg.clone(), 10_000, 100);
    cfg.outages.push(Outage {
        start_s: 0.3,
        duration_s: 0.2,
        direction: OutageDirection::Both,
    });
    let (cut, s) = byte_by_byte(cfg, 10_000, 100);
    for (k, (p, c)) in plain.iter().zip(&cut).enumerate() {
        let in_window = (3_000..5_000).contains(&k);
        assert_eq!(*c, *p && !in_window, "byte {k}");
    }
    assert!(s.bytes_dropped_on_line > 0 && s.bytes_dropped_outage > 0);
}

#[test]
fn an_outage_loses_exactly_the_bytes_in_its_window_and_only_its_directions() {
    for direction in [
        OutageDirection::Both,
        OutageDirection::HostToMcu,
        OutageDirection::McuToHost,
    ] {
        let mut cfg = SimLinkConfig::symmetric(fast_line(FaultConfig::NONE), 1);
        cfg.outages = vec![Outage {
            start_s: 0.2,
            duration_s: 0.05,
            direction,
        }];
        let mut l = SimLink::new(cfg).unwrap();
        let mut arrived = [Vec::new(), Vec::new()];
        let mut buf = [0u8; 16];
        // One byte each way every 100 us for 0.4 s.
        for k in 0..4_000u64 {
            l.advance(k * 100);
            l.host().write(&[1]).unwrap();
            l.mcu().write(&[2]).unwrap();
            l.advance(k * 100 + 10);
            arrived[0].push(l.mcu().read(&mut buf).unwrap() == 1);
            arrived[1].push(l.host().read(&mut buf).unwrap() == 1);
        }
        for (d, got) in [Direction::HostToMcu, Direction::McuToHost]
            .into_iter()
            .zip(&arrived)
        {
            let cut = direction.covers(d);
            // Written at k * 100 us: lost exactly for 200 000 <= t < 250 000.
            for (k, a) in got.iter().enumerate() {
                let lost = cut && (2_000..2_500).contains(&k);
                assert_eq!(*a, !lost, "{direction:?} {d:?} byte {k}");
            }
            let s = l.stats(d);
            assert_eq!(s.bytes_dropped_outage, if cut { 500 } else { 0 });
        }
    }
    // Bytes queued before the window: those whose first bit goes out in it are lost.
    let mut cfg = SimLinkConfig::symmetric(fast_line(FaultConfig::NONE), 1);
    cfg.outages = vec![Outage {
        start_s: 0.2,
        duration_s: 0.001,
        direction: OutageDirection::HostToMcu,
    }];
    let mut l = SimLink::new(cfg).unwrap();
    l.advance(199_950);
    l.host().write(&[0, 1, 2, 3, 4, 5, 6, 7, 8, 9]).unwrap();
    // Starts at 199 950, 199 960, ..., 200 040 us: bytes 0-4 before the window, 5-9 in it.
    l.advance(1_000_000);
    let mut buf = [0u8; 16];
    let n = l.mcu().read(&mut buf).unwrap();
    assert_eq!(&buf[..n], &[0, 1, 2, 3, 4]);
    // After the window the line carries bytes again.
    l.host().write(&[42]).unwrap();
    l.advance(1_000_010);
    assert_eq!(l.mcu().read(&mut buf).unwrap(), 1);
}

#[test]
fn bad_bursts_and_outages_are_refused_naming_the_field() {
    let refused = |faults: FaultConfig| {
        let line = LineConfig {
            faults,
            ..LineConfig::default()
        };
        SimLink::new(SimLinkConfig::symmetric(line, 0)).err()
    };
    for len in [0.5, 0.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(
                refused(bursts(0.1, len, 1.0, 0.0)),
                Some(SimLinkConfigError::BadBurstLength { .. })
            ),
            "{len}"
        );
    }
    for (faults, field) in [
        (bursts(1.5, 4.0, 1.0, 0.0), "burst.enter_probability"),
        (bursts(0.1, 4.0, -0.1, 0.0), "burst.drop_probability"),
        (
            bursts(0.1, 4.0, 1.0, f64::NAN),
            "burst.bit_flip_probability",
        ),
    ] {
        let err = refused(faults);
        assert!(
            matches!(err, Some(SimLinkConfigError::BadProbability { field: f, .. }) if f == field),
            "{field}: {err:?}"
        );
    }
    let outage = |start_s, duration_s| Outage {
        start_s,
        duration_s,
        direction: OutageDirection::Both,
    };
    for (o, field) in [
        (outage(-1.0, 1.0), "start_s"),
        (outage(f64::NAN, 1.0), "start_s"),
        (outage(1.0, 0.0), "duration_s"),
        (outage(1.0, f64::INFINITY), "duration_s"),
    ] {
        let cfg = SimLinkConfig {
            outages: vec![outage(0.0, 1.0), o],
            ..SimLinkConfig::default()
        };
        let err = SimLink::new(cfg).err();
        assert!(
            matches!(
                err,
                Some(SimLinkConfigError::BadOutage { index: 1, field: f, .. }) if f == field
            ),
            "{field}: {err:?}"
        );
    }
}
