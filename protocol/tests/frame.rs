//! Frame encoding and one-shot decoding: sizes, wire form, round trips, corruption.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::{frame_of, host_samples, mcu_samples};
use postcard::experimental::max_size::MaxSize;
use serde::ser::{Serialize, SerializeTuple, Serializer};
use vpf_protocol::*;

/// Raw bytes serialized by postcard without a length prefix (a tuple of u8).
struct Raw<'a>(&'a [u8]);

impl Serialize for Raw<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(self.0.len())?;
        for b in self.0 {
            t.serialize_element(b)?;
        }
        t.end()
    }
}

#[test]
fn max_frame_sizes_are_the_documented_numbers() {
    assert_eq!(HostToMcu::POSTCARD_MAX_SIZE, 108);
    assert_eq!(McuToHost::POSTCARD_MAX_SIZE, 66);
    assert_eq!(HOST_TO_MCU_MAX_FRAME, 114);
    assert_eq!(MCU_TO_HOST_MAX_FRAME, 72);
}

#[test]
fn the_largest_messages_fill_the_max_frame_exactly() {
    // Varints at their longest (u32::MAX: 5 bytes, u16::MAX: 3 bytes).
    let p = ControlParams {
        tick_hz: u16::MAX,
        measurement_timeout_ms: u32::MAX,
        measurement_stop_ms: u32::MAX,
        link_timeout_ms: u32::MAX,
        ..ControlParams::default()
    };
    assert_eq!(
        frame_of(&HostToMcu::Configure(p)).len(),
        HOST_TO_MCU_MAX_FRAME
    );
    let t = Telemetry {
        tick: u32::MAX,
        state: ControllerState::Finished,
        target_index: u16::MAX,
        t_segment_s: 1.0,
        v_mps: 1.0,
        omega_radps: 1.0,
        v_law_mps: 1.0,
        omega_law_radps: 1.0,
        omega_t_radps: 1.0,
        m_d: 1.0,
        wheel_left_radps: 1.0,
        wheel_right_radps: 1.0,
        odometry_m: 1.0,
        left_duty: 1.0,
        right_duty: 1.0,
        faults: u16::MAX,
        boot_id: u32::MAX,
    };
    assert_eq!(
        frame_of(&McuToHost::Telemetry(t)).len(),
        MCU_TO_HOST_MAX_FRAME
    );
}

#[test]
fn crc_is_crc32_iso_hdlc_and_frame_is_cobs_then_delimiter() {
    // CRC-32/ISO-HDLC check value of "123456789" is 0xCBF43926, appended little-endian; no zero
    // anywhere, so COBS is one code byte (13 data bytes + 1) and the frame ends with 0x00.
    let frame = frame_of(&Raw(b"123456789"));
    let mut expected = vec![14u8];
    expected.extend_from_slice(b"123456789");
    expected.extend_from_slice(&[0x26, 0x39, 0xF4, 0xCB, 0x00]);
    assert_eq!(frame, expected);
}

#[test]
fn frames_match_postcard_crc32_then_cobs() {
    // Our CRC(COBS(slice)) nesting must equal "postcard::to_slice_crc32, then COBS" byte for byte,
    // and postcard's from_bytes_crc32 must accept the COBS-decoded body.
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
    for msg in host_samples() {
        let mut raw_buf = [0u8; 128];
        let raw = postcard::to_slice_crc32(&msg, &mut raw_buf, crc.digest())
            .unwrap()
            .to_vec();
        let mut cobs_buf = [0u8; 128];
        let flavor =
            postcard::ser_flavors::Cobs::try_new(postcard::ser_flavors::Slice::new(&mut cobs_buf))
                .unwrap();
        let reference = postcard::serialize_with_flavor(&Raw(&raw), flavor)
            .unwrap()
            .to_vec();
        assert_eq!(frame_of(&msg), reference, "{msg:?}");
        let back: HostToMcu = postcard::from_bytes_crc32(&raw, crc.digest()).unwrap();
        assert_eq!(back, msg);
    }
}

#[test]
fn every_frame_has_a_single_zero_at_the_end_and_fits_its_bound() {
    for f in host_samples().iter().map(frame_of) {
        assert!(f.len() <= HOST_TO_MCU_MAX_FRAME);
        assert_eq!(f.iter().position(|&b| b == 0), Some(f.len() - 1));
    }
    for f in mcu_samples().iter().map(frame_of) {
        assert!(f.len() <= MCU_TO_HOST_MAX_FRAME);
        assert_eq!(f.iter().position(|&b| b == 0), Some(f.len() - 1));
    }
}

#[test]
fn every_variant_round_trips_one_shot_both_directions() {
    for msg in host_samples() {
        let mut f = frame_of(&msg);
        assert_eq!(decode::<HostToMcu>(&mut f), Ok(msg));
        // The delimiter is optional for one-shot decoding.
        let mut f = frame_of(&msg);
        let n = f.len() - 1;
        assert_eq!(decode::<HostToMcu>(&mut f[..n]), Ok(msg));
    }
    for msg in mcu_samples() {
        let mut f = frame_of(&msg);
        assert_eq!(decode::<McuToHost>(&mut f), Ok(msg));
    }
}

#[test]
fn encode_fits_exactly_sized_buffers_and_refuses_smaller() {
    for msg in host_samples() {
        let need = frame_of(&msg).len();
        let mut buf = vec![0u8; need];
        assert_eq!(encode(&msg, &mut buf), Ok(need));
        // Every shorter buffer is refused cleanly (never a panic inside the COBS flavor).
        for len in 0..need {
            let mut small = vec![0u8; len];
            assert_eq!(
                encode(&msg, &mut small),
                Err(FrameError::BufferTooSmall),
                "{len}"
            );
        }
    }
}

#[test]
fn one_shot_decode_classifies_errors() {
    let mut f = frame_of(&HostToMcu::Start);
    // Body [code, 0x04, crc x4]: flip a CRC bit.
    f[3] ^= 0x10;
    assert_eq!(decode::<HostToMcu>(&mut f), Err(FrameError::Crc));
    // Too short to hold a CRC.
    assert_eq!(
        decode::<HostToMcu>(&mut [0x03, 0x11, 0x22]),
        Err(FrameError::Crc)
    );
    assert_eq!(decode::<HostToMcu>(&mut []), Err(FrameError::Crc));
    // Truncated COBS block.
    assert_eq!(
        decode::<HostToMcu>(&mut [0x09, 0x11, 0x22]),
        Err(FrameError::Cobs)
    );
    // Valid CRC, unknown variant (HostToMcu has 7 variants), and the wrong direction.
    let mut f = frame_of(&200u8);
    assert_eq!(decode::<HostToMcu>(&mut f), Err(FrameError::Message));
    let mut f = frame_of(&HostToMcu::Heartbeat);
    assert_eq!(decode::<McuToHost>(&mut f), Err(FrameError::Message));
    // Valid CRC and a valid message followed by extra bytes.
    let mut f = frame_of(&Raw(&[0x05, 0x05]));
    assert_eq!(decode::<HostToMcu>(&mut f), Err(FrameError::Message));
    let mut f = frame_of(&Raw(&[0x05]));
    assert_eq!(decode::<HostToMcu>(&mut f), Ok(HostToMcu::Stop));
}

#[test]
fn every_fault_code_is_listed_once_with_its_own_bit() {
    // A code missing from `FaultCode::ALL` would never be turned back from its bit.
    let bits: Vec<u16> = FaultCode::ALL.iter().map(|c| c.bit()).collect();
    let all = bits.iter().fold(0u16, |acc, b| acc | b);
    assert_eq!(all.count_ones() as usize, bits.len(), "{bits:?}");
    assert!(bits.iter().all(|b| b.count_ones() == 1), "{bits:?}");
    // The bits are the low ones, in order: ALL lists the codes in bit order.
    assert_eq!(all, (1u16 << bits.len()) - 1, "{bits:?}");
    assert!(bits.windows(2).all(|w| w[0] < w[1]), "{bits:?}");
}
