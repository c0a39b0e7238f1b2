//! Property tests of the slice path of the stream decoder (`Decoder::take`): on any traffic
//! (valid frames, garbage, corrupted and oversize frames) in any chunking it yields the same
//! messages and counters as feeding the same bytes one at a time.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::{any_host_msg, chunks, frame_of};
use proptest::prelude::*;
use vpf_protocol::*;

/// Every message `take` yields for `chunk`, in order.
fn take_all(dec: &mut HostToMcuDecoder, mut chunk: &[u8]) -> Vec<HostToMcu> {
    let mut out = Vec::new();
    while let Some((msg, rest)) = dec.take(chunk) {
        out.push(msg);
        chunk = rest;
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn take_agrees_with_byte_by_byte_decoding(
        parts in prop::collection::vec(
            (any_host_msg(), prop::collection::vec(any::<u8>(), 0..300), 0u8..4,
             any::<prop::sample::Index>(), any::<u8>()),
            1..12),
        sizes in prop::collection::vec(1usize..200, 1..20),
    ) {
        let mut bytes = Vec::new();
        for (msg, garbage, mode, at, value) in &parts {
            match mode {
                // A valid frame.
                0 => bytes.extend(frame_of(msg)),
                // A frame with one byte changed (a delimiter possibly among them).
                1 => {
                    let mut f = frame_of(msg);
                    let i = at.index(f.len());
                    f[i] = *value;
                    bytes.extend(f);
                }
                // Garbage, possibly with delimiters and longer than a frame.
                2 => bytes.extend(garbage),
                // A valid frame with garbage (no delimiter) glued before it.
                _ => {
                    bytes.extend(garbage.iter().map(|&b| b.max(1)));
                    bytes.extend(frame_of(msg));
                }
            }
        }
        let mut by_byte = HostToMcuDecoder::new();
        let expected: Vec<HostToMcu> = bytes.iter().filter_map(|&b| by_byte.push(b)).collect();
        let mut sliced = HostToMcuDecoder::new();
        let mut got = Vec::new();
        for c in chunks(&bytes, &sizes) {
            got.extend(take_all(&mut sliced, c));
        }
        prop_assert_eq!(&got, &expected);
        prop_assert_eq!(sliced.stats(), by_byte.stats());
        // A valid frame right after a delimiter always decodes.
        let clean = parts.iter().enumerate().filter(|(i, p)| p.2 == 0 && (*i == 0 || parts[i - 1].2 == 0)).count();
        prop_assert!(got.len() >= clean);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// A measurement decoded alone agrees with the `HostToMcu` decoding of the same message
    /// bytes, for every message (valid or with a byte changed).
    #[test]
    fn a_measurement_decoded_alone_is_the_host_message(
        msg in any_host_msg(),
        at in any::<prop::sample::Index>(),
        value in any::<u8>(),
        edit in any::<bool>(),
    ) {
        let mut buf = [0u8; 256];
        let mut body = postcard::to_slice(&msg, &mut buf).unwrap().to_vec();
        if edit {
            let i = at.index(body.len());
            body[i] = value;
        }
        check_alone_against_whole(&body)?;
        if !edit {
            let mut slot = measurement_wire::EMPTY_MEASUREMENT;
            prop_assert_eq!(
                measurement_wire::decode_measurement(&body, &mut slot).is_some(),
                matches!(msg, HostToMcu::Measurement(_))
            );
        }
    }

    /// Arbitrary bytes after the measurement's variant index: the same verdict and value as
    /// the serde decoding (overlong and oversized varints, short and long bodies).
    #[test]
    fn arbitrary_measurement_fields_decode_as_serde_decodes_them(
        fields in prop::collection::vec(
            prop_oneof![any::<u8>(), Just(0u8), Just(0x80u8), Just(0xFFu8), Just(0x0Fu8), Just(0x10u8)],
            0..40),
    ) {
        let mut body = vec![measurement_wire::MEASUREMENT_VARIANT];
        body.extend(fields);
        check_alone_against_whole(&body)?;
    }
}

/// The measurement read alone agrees with the `HostToMcu` decoding of `body`.
fn check_alone_against_whole(body: &[u8]) -> Result<(), TestCaseError> {
    let whole = frame::decode_body::<HostToMcu>(body);
    let mut slot = measurement_wire::EMPTY_MEASUREMENT;
    match measurement_wire::decode_measurement(body, &mut slot) {
        Some(Ok(())) => {
            // Compared by their encodings: bit for bit, NaNs included.
            let whole = whole.map_err(|e| TestCaseError::fail(format!("serde refused it: {e}")))?;
            let (mut a, mut b) = ([0u8; 256], [0u8; 256]);
            let alone = postcard::to_slice(&HostToMcu::Measurement(slot), &mut a).unwrap();
            let whole = postcard::to_slice(&whole, &mut b).unwrap();
            prop_assert_eq!(&alone[..], &whole[..]);
            prop_assert_eq!(&alone[..], body);
        }
        Some(Err(e)) => {
            prop_assert_eq!(e, FrameError::Message);
            prop_assert!(whole.is_err(), "{:?}", whole);
        }
        None => prop_assert!(!matches!(whole, Ok(HostToMcu::Measurement(_)))),
    }
    Ok(())
}

#[test]
fn take_returns_the_bytes_after_the_frame() {
    let a = HostToMcu::Heartbeat;
    let b = HostToMcu::PlanFrom { first_index: 3 };
    let mut bytes = frame_of(&a);
    let first_len = bytes.len();
    bytes.extend(frame_of(&b));
    let mut dec = HostToMcuDecoder::new();
    let (msg, rest) = dec.take(&bytes).unwrap();
    assert_eq!(msg, a);
    assert_eq!(rest, &bytes[first_len..]);
    let (msg, rest) = dec.take(rest).unwrap();
    assert_eq!(msg, b);
    assert!(rest.is_empty());
    assert_eq!(dec.take(rest), None);
    // A frame split over two calls: nothing from the first part, the message from the second.
    let f = frame_of(&b);
    assert_eq!(dec.take(&f[..4]), None);
    assert_eq!(dec.take(&f[4..]), Some((b, &[][..])));
    assert_eq!(dec.stats().frames_ok, 3);
}
