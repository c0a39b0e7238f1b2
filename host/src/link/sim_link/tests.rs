//! Tests of the simulated line: timing, queueing, faults and their reproducibility.

use super::*;

fn line(baud: u32, latency_us: u64) -> LineConfig {
    LineConfig {
        baud,
        latency_us,
        ..LineConfig::default()
    }
}

fn link(cfg: LineConfig, seed: u64) -> SimLink {
    SimLink::new(SimLinkConfig::symmetric(cfg, seed)).unwrap()
}

/// Reads everything the MCU end has at time `t_us`.
fn mcu_read_at(l: &mut SimLink, t_us: u64) -> Vec<u8> {
    l.advance(t_us);
    let mut buf = [0u8; 4096];
    let n = l.mcu().read(&mut buf).unwrap();
    buf[..n].to_vec()
}

#[test]
fn a_100_byte_burst_at_115200_takes_8_7_ms_plus_latency_in_order_never_early() {
    let mut l = link(line(115_200, 500), 0);
    let burst: Vec<u8> = (0..100).collect();
    l.host().write(&burst).unwrap();
    let byte_us = 10.0 * 1e6 / 115_200.0; // 86.806 us
    let mut got = Vec::new();
    let mut first_at = None;
    let mut last_at = None;
    for t in 0..=12_000u64 {
        let new = mcu_read_at(&mut l, t);
        if !new.is_empty() {
            first_at.get_or_insert(t);
            last_at = Some(t);
        }
        got.extend(new);
        // Byte k (0-based) has its last bit out at (k+1) * byte_us: none may come sooner.
        let may = ((t as f64 - 500.0) / byte_us + 1e-9)
            .floor()
            .clamp(0.0, 100.0) as usize;
        assert!(
            got.len() <= may,
            "t={t}: {} bytes, at most {may}",
            got.len()
        );
        // And none may be late by a microsecond or more.
        let must = ((t as f64 - 500.0 - 1.0) / byte_us)
            .floor()
            .clamp(0.0, 100.0) as usize;
        assert!(
            got.len() >= must,
            "t={t}: {} bytes, at least {must}",
            got.len()
        );
    }
    assert_eq!(got, burst);
    // First byte: 500 + 86.8 -> 587 us; last: 500 + 8680.6 -> 9181 us.
    assert_eq!(first_at, Some(587));
    assert_eq!(last_at, Some(9181));
    let s = l.stats(Direction::HostToMcu);
    assert_eq!(
        (s.bytes_written, s.bytes_delivered, s.bytes_dropped()),
        (100, 100, 0)
    );
    // The other direction saw nothing.
    assert_eq!(l.stats(Direction::McuToHost), LineStats::default());
}

#[test]
fn bytes_queue_behind_each_other_and_an_idle_line_gives_no_credit() {
    let mut l = link(line(115_200, 0), 0);
    l.host().write(&[1; 10]).unwrap();
    l.advance(100);
    l.host().write(&[2; 10]).unwrap();
    // The 11th byte starts when the 10th is out (868.1 us), not at 100 us: out at 954.9 us.
    assert_eq!(mcu_read_at(&mut l, 954), vec![1; 10]);
    assert_eq!(mcu_read_at(&mut l, 955), vec![2]);
    // The 20th byte is out at 1736.1 us.
    assert_eq!(mcu_read_at(&mut l, 1736), vec![2; 8]);
    assert_eq!(mcu_read_at(&mut l, 1737), vec![2]);
    // Written long after the line went idle: one byte time from the write.
    l.advance(5_000);
    l.host().write(&[3]).unwrap();
    assert_eq!(mcu_read_at(&mut l, 5_086), Vec::<u8>::new());
    assert_eq!(mcu_read_at(&mut l, 5_087), vec![3]);
}

#[test]
fn the_clock_does_not_go_back_and_reads_can_be_partial() {
    let mut l = link(line(1_000_000, 0), 0);
    l.host().write(&[7, 8, 9]).unwrap();
    l.advance(100);
    l.advance(5);
    assert_eq!(l.now_us(), 100);
    assert_eq!(l.mcu().available(), 3);
    let mut two = [0u8; 2];
    assert_eq!(l.mcu().read(&mut two).unwrap(), 2);
    assert_eq!(two, [7, 8]);
    assert_eq!(l.pending(Direction::HostToMcu), 1);
    assert_eq!(mcu_read_at(&mut l, 100), vec![9]);
}

#[test]
fn a_full_tx_queue_drops_and_counts() {
    let cfg = LineConfig {
        tx_queue_bytes: Some(16),
        ..line(115_200, 0)
    };
    let mut l = link(cfg, 0);
    let burst: Vec<u8> = (0..100).collect();
    l.host().write(&burst).unwrap();
    let s = l.stats(Direction::HostToMcu);
    assert_eq!((s.bytes_written, s.bytes_dropped_queue_full), (100, 84));
    // After 8 byte times (694.4 us) half the queue is free again.
    l.advance(695);
    l.host().write(&burst).unwrap();
    let got = mcu_read_at(&mut l, 1_000_000);
    let mut want: Vec<u8> = (0..16).collect();
    want.extend(0..8);
    assert_eq!(got, want);
    let s = l.stats(Direction::HostToMcu);
    assert_eq!(s.bytes_dropped_queue_full, 84 + 92);
    assert_eq!(s.bytes_delivered, 24);
}

/// Sends `n` bytes (pattern i % 251) host -> MCU in 1 ms ticks at 1 Mbaud and returns what
/// arrived and the stats.
pub(super) fn run_faulty(faults: FaultConfig, seed: u64, n: usize) -> (Vec<u8>, LineStats) {
    let cfg = LineConfig {
        faults,
        ..line(1_000_000, 0)
    };
    let mut l = link(cfg, seed);
    let sent: Vec<u8> = (0..n).map(|i| (i % 251) as u8).collect();
    let mut got = Vec::new();
    for (tick, chunk) in sent.chunks(50).enumerate() {
        l.advance(tick as u64 * 1_000);
        l.host().write(chunk).unwrap();
        got.extend(mcu_read_at(&mut l, tick as u64 * 1_000));
    }
    got.extend(mcu_read_at(&mut l, 1_000_000_000));
    (got, l.stats(Direction::HostToMcu))
}

#[test]
fn bit_flips_are_counted_exactly_and_match_the_rate() {
    let p = 0.01;
    let n = 100_000;
    let (got, s) = run_faulty(
        FaultConfig {
            drop_probability: 0.0,
            bit_flip_probability: p,
            burst: None,
        },
        7,
        n,
    );
    assert_eq!(got.len(), n);
    let differing = got
        .iter()
        .enumerate()
        .filter(|&(i, &b)| b != (i % 251) as u8)
        .count() as u64;
    assert_eq!(differing, s.bytes_corrupted);
    // P(byte corrupted) = 1 - (1 - p)^8 = 7.73%: 7727 expected, sd 84.
    let expected = n as f64 * (1.0 - (1.0 - p).powi(8));
    assert!(
        (s.bytes_corrupted as f64 - expected).abs() < 5.0 * 84.0,
        "{s:?}"
    );
    assert_eq!(s.bytes_delivered, n as u64);
}

#[test]
fn line_drops_are_counted_and_match_the_rate() {
    let n = 100_000;
    let (got, s) = run_faulty(
        FaultConfig {
            drop_probability: 0.1,
            bit_flip_probability: 0.0,
            burst: None,
        },
        11,
        n,
    );
    assert_eq!(got.len() as u64 + s.bytes_dropped_on_line, n as u64);
    assert_eq!(s.bytes_delivered, got.len() as u64);
    // 10000 expected, sd 95.
    assert!(
        (s.bytes_dropped_on_line as f64 - 10_000.0).abs() < 5.0 * 95.0,
        "{s:?}"
    );
    assert_eq!(s.bytes_corrupted, 0);
}

#[test]
fn faults_are_reproducible_per_seed_and_off_by_default() {
    let faults = FaultConfig {
        drop_probability: 0.05,
        bit_flip_probability: 0.002,
        burst: None,
    };
    let a = run_faulty(faults, 42, 20_000);
    let b = run_faulty(faults, 42, 20_000);
    let c = run_faulty(faults, 43, 20_000);
    assert_eq!(a, b);
    assert_ne!(a.0, c.0);
    let clean = run_faulty(FaultConfig::NONE, 42, 20_000);
    assert_eq!(clean.0.len(), 20_000);
    assert_eq!(clean.1.bytes_dropped() + clean.1.bytes_corrupted, 0);
}

#[test]
fn the_two_directions_are_independent() {
    let mut l = link(line(115_200, 200), 3);
    l.host().write(b"to mcu").unwrap();
    l.mcu().write(b"to host, longer").unwrap();
    l.advance(10_000);
    let mut buf = [0u8; 64];
    let n = l.host().read(&mut buf).unwrap();
    assert_eq!(&buf[..n], b"to host, longer");
    let n = l.mcu().read(&mut buf).unwrap();
    assert_eq!(&buf[..n], b"to mcu");
    assert_eq!(l.stats(Direction::HostToMcu).bytes_delivered, 6);
    assert_eq!(l.stats(Direction::McuToHost).bytes_delivered, 15);
}

#[test]
fn set_faults_applies_from_now_on() {
    let mut l = link(line(1_000_000, 0), 5);
    l.host().write(&[0x55; 1000]).unwrap();
    l.set_faults(
        Direction::HostToMcu,
        FaultConfig {
            drop_probability: 1.0,
            bit_flip_probability: 0.0,
            burst: None,
        },
    )
    .unwrap();
    l.host().write(&[0x55; 1000]).unwrap();
    assert_eq!(mcu_read_at(&mut l, 1_000_000).len(), 1000);
    assert_eq!(l.stats(Direction::HostToMcu).bytes_dropped_on_line, 1000);
}

#[test]
fn invalid_configs_are_refused() {
    let zero = SimLinkConfig {
        mcu_to_host: line(0, 0),
        ..SimLinkConfig::default()
    };
    assert_eq!(
        SimLink::new(zero).err(),
        Some(SimLinkConfigError::ZeroBaud(Direction::McuToHost))
    );
    for p in [-0.1, 1.5, f64::NAN] {
        let bad = LineConfig {
            faults: FaultConfig {
                drop_probability: 0.0,
                bit_flip_probability: p,
                burst: None,
            },
            ..LineConfig::default()
        };
        let err = SimLink::new(SimLinkConfig::symmetric(bad, 0)).err();
        assert!(
            matches!(
                err,
                Some(SimLinkConfigError::BadProbability {
                    direction: Direction::HostToMcu,
                    field: "bit_flip_probability",
                    ..
                })
            ),
            "{p}: {err:?}"
        );
    }
}
