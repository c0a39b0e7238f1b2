//! Property tests of the stream decoder on random bytes and on random valid traffic with garbage.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::{any_host_msg, any_mcu_msg, chunks, frame_of};
use proptest::prelude::*;
use vpf_protocol::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Random bytes in random chunks: never a panic, never a message (a random frame passes
    /// CRC-32 with probability 2^-32), and every non-empty frame is accounted for.
    #[test]
    fn random_bytes_never_yield_a_message(
        bytes in prop::collection::vec(any::<u8>(), 0..2000),
        sizes in prop::collection::vec(1usize..100, 1..20),
    ) {
        let mut host = HostToMcuDecoder::new();
        let mut mcu = McuToHostDecoder::new();
        for c in chunks(&bytes, &sizes) {
            prop_assert_eq!(host.feed(c).count(), 0);
            prop_assert_eq!(mcu.feed(c).count(), 0);
        }
        // Frames closed by a delimiter that were non-empty: each counted exactly once (oversize
        // frames are counted when they overflow, before their delimiter: at most one extra).
        let closed = bytes.split(|&b| b == 0).rev().skip(1).filter(|f| !f.is_empty()).count() as u32;
        for stats in [host.stats(), mcu.stats()] {
            prop_assert_eq!(stats.frames_ok, 0);
            prop_assert!(stats.dropped() >= closed && stats.dropped() <= closed + 1);
        }
    }

    /// One-shot decode of arbitrary bytes never panics and never succeeds.
    #[test]
    fn one_shot_decode_of_random_bytes_fails(mut bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        prop_assert!(decode::<HostToMcu>(&mut bytes.clone()).is_err());
        prop_assert!(decode::<McuToHost>(&mut bytes).is_err());
    }

    /// The stream decoder decodes COBS as the bytes arrive; the one-shot decode does it in place
    /// afterwards: on any frame body (random bytes, a valid frame, or a valid frame with bytes
    /// changed) both give the same message or the same error class.
    #[test]
    fn stream_and_one_shot_decoding_agree(
        h in any_host_msg(),
        garbage in prop::collection::vec(1u8..=255, 0..120),
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..3),
        mode in 0u8..3,
    ) {
        let mut body = match mode {
            0 => garbage,
            _ => frame_of(&h)[..frame_of(&h).len() - 1].to_vec(),
        };
        if mode == 2 && !body.is_empty() {
            for (at, value) in &edits {
                let i = at.index(body.len());
                body[i] = (*value).max(1);
            }
        }
        let one_shot = decode::<HostToMcu>(&mut body.clone());
        let mut dec = HostToMcuDecoder::new();
        let mut framed = body.clone();
        framed.push(0);
        let got: Vec<HostToMcu> = dec.feed(&framed).collect();
        let s = dec.stats();
        match one_shot {
            Ok(m) => prop_assert_eq!(got, vec![m]),
            Err(e) => {
                prop_assert!(got.is_empty());
                // An empty frame is skipped silently, an oversize one counted as such.
                if !body.is_empty() && body.len() < HOST_TO_MCU_MAX_FRAME {
                    let counted = match e {
                        FrameError::Crc => s.crc_errors,
                        FrameError::Message => s.unknown_message,
                        _ => s.cobs_errors,
                    };
                    prop_assert_eq!((counted, s.dropped()), (1, 1), "{:?} {:?}", e, s);
                }
            }
        }
    }

    /// Random valid messages round trip and their frames respect the maximum sizes.
    #[test]
    fn random_messages_round_trip(h in any_host_msg(), m in any_mcu_msg()) {
        let mut f = frame_of(&h);
        prop_assert!(f.len() <= HOST_TO_MCU_MAX_FRAME);
        prop_assert_eq!(decode::<HostToMcu>(&mut f), Ok(h));
        let mut f = frame_of(&m);
        prop_assert!(f.len() <= MCU_TO_HOST_MAX_FRAME);
        prop_assert_eq!(decode::<McuToHost>(&mut f), Ok(m));
    }

    /// Valid frames interleaved with random garbage, chunked randomly, yield only messages that
    /// were sent, in order. Garbage not ended by a `0x00` glues onto the following frame and
    /// costs it; so the messages that must arrive are exactly those whose frame directly follows
    /// a `0x00` (or starts the stream), and no other message may arrive.
    #[test]
    fn traffic_with_garbage_yields_exactly_the_cleanly_delimited_messages(
        traffic in prop::collection::vec(
            (any_host_msg(), prop::collection::vec(any::<u8>(), 0..40), any::<bool>()),
            1..25,
        ),
        sizes in prop::collection::vec(1usize..64, 1..10),
    ) {
        let mut stream = Vec::new();
        let mut expected = Vec::new();
        for (msg, garbage, lead_zero) in &traffic {
            stream.extend_from_slice(garbage);
            if *lead_zero {
                stream.push(0);
            }
            if stream.last().is_none_or(|&b| b == 0) {
                expected.push(*msg);
            }
            stream.extend(frame_of(msg));
        }
        let mut dec = HostToMcuDecoder::new();
        let mut got = Vec::new();
        for c in chunks(&stream, &sizes) {
            got.extend(dec.feed(c));
        }
        prop_assert_eq!(&got, &expected);
        prop_assert_eq!(dec.stats().frames_ok as usize, expected.len());
    }

    /// Same for the MCU -> host direction, with a resync `0x00` always sent: nothing is lost.
    #[test]
    fn mcu_traffic_with_delimited_garbage_loses_nothing(
        traffic in prop::collection::vec(
            (any_mcu_msg(), prop::collection::vec(any::<u8>(), 0..40)),
            1..25,
        ),
        sizes in prop::collection::vec(1usize..64, 1..10),
    ) {
        let mut stream = Vec::new();
        for (msg, garbage) in &traffic {
            stream.extend_from_slice(garbage);
            stream.push(0);
            stream.extend(frame_of(msg));
        }
        let mut dec = McuToHostDecoder::new();
        let mut got = Vec::new();
        for c in chunks(&stream, &sizes) {
            got.extend(dec.feed(c));
        }
        let sent: Vec<McuToHost> = traffic.iter().map(|(m, _)| *m).collect();
        prop_assert_eq!(got, sent);
    }
}
