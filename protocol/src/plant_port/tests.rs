//! Round trips and error cases of the plant-port codec.

use super::*;

#[test]
fn board_packets_round_trip_at_their_stated_length() {
    let tick = BoardPacket::Tick(TickReport {
        tick: 7,
        time_us: 70_000,
        left_radps: 1.5,
        right_radps: -2.25,
        left_duty: 0.125,
        right_duty: -0.5,
        odometry_m: 12.75,
        probe: TickProbe {
            state: 2,
            target_index: 3,
            switched: true,
            v_law_mps: 0.3,
            omega_law_radps: -0.1,
            omega_t_radps: 0.05,
            m_d: 0.7,
            v_mps: 0.29,
            omega_radps: -0.09,
        },
        host_tx_total: 1234,
        tick_systick_counts: 3456,
    });
    let ack = BoardPacket::RxAck(RxAckReport {
        host_rx_total: 99,
        frames_ok: 3,
        systick_counts: 1665,
        invalid: 1,
        ..RxAckReport::default()
    });
    let off = BoardPacket::MotorsOff(FaultPath::HardFault);
    let duty = BoardPacket::Duty {
        left_duty: 0.25,
        right_duty: -0.75,
    };
    for (p, len) in [
        (tick, TICK_LEN),
        (ack, RX_ACK_LEN),
        (off, MOTORS_OFF_LEN),
        (duty, DUTY_LEN),
    ] {
        let mut buf = [0u8; MAX_LEN];
        let n = p.encode(&mut buf);
        assert_eq!(n, len);
        assert_eq!(board_packet_len(buf[0], buf[1]), Ok(len));
        assert_eq!(BoardPacket::decode(&buf[..n]), Ok(p));
        assert_eq!(
            BoardPacket::decode(&buf[..n - 1]),
            Err(PlantPortError::Short)
        );
    }
}

#[test]
fn plant_packets_round_trip_and_bad_bytes_are_named() {
    let go = PlantPacket::Go {
        left_count: -5,
        right_count: 1 << 20,
        host_tx_total: 77,
    };
    let expect = PlantPacket::Expect { host_tx_total: 9 };
    for (p, len) in [
        (go, GO_LEN),
        (expect, EXPECT_LEN),
        (
            PlantPacket::Run {
                left_count: 3,
                right_count: -1 << 24,
            },
            RUN_LEN,
        ),
        (PlantPacket::Inject(FaultPath::Panic), INJECT_LEN),
    ] {
        let mut buf = [0u8; MAX_LEN];
        let n = p.encode(&mut buf);
        assert_eq!((n, plant_packet_len(buf[0], buf[1])), (len, Ok(len)));
        assert_eq!(PlantPacket::decode(&buf[..n]), Ok(p));
    }
    assert_eq!(
        plant_packet_len(0x00, b'G'),
        Err(PlantPortError::BadSync(0))
    );
    assert_eq!(
        plant_packet_len(SYNC, b'x'),
        Err(PlantPortError::UnknownKind(b'x'))
    );
    assert_eq!(
        PlantPacket::decode(&[SYNC, b'P', 9]),
        Err(PlantPortError::UnknownFault(9))
    );
    for f in FaultPath::ALL {
        assert_eq!(FaultPath::from_code(f.code()), Some(f));
        assert!(exit_code(f) > 100);
    }
    for c in 0..6 {
        assert_eq!(state_from_code(c).map(state_code), Some(c));
    }
    assert_eq!(state_from_code(6), None);
}
