//! Streaming decoder: round trips through every chunking, bit flips, garbage, oversize, empties.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::{frame_of, host_samples, mcu_samples};
use vpf_protocol::*;

#[test]
fn every_variant_round_trips_through_the_stream_decoders() {
    let host = host_samples();
    let stream: Vec<u8> = host.iter().flat_map(frame_of).collect();
    for chunk in [1, 2, 3, 7, 64, stream.len()] {
        let mut dec = HostToMcuDecoder::new();
        let got: Vec<HostToMcu> = stream
            .chunks(chunk)
            .flat_map(|c| dec.feed(c).collect::<Vec<_>>())
            .collect();
        assert_eq!(got, host, "chunk {chunk}");
        assert_eq!(dec.stats().frames_ok as usize, host.len());
        assert_eq!(dec.dropped(), 0);
    }
    let mcu = mcu_samples();
    let mut dec = McuToHostDecoder::new();
    let mut got = Vec::new();
    for byte in mcu.iter().flat_map(frame_of) {
        got.extend(dec.push(byte));
    }
    assert_eq!(got, mcu);
    assert_eq!(dec.stats().frames_ok as usize, mcu.len());
    assert_eq!(dec.dropped(), 0);
}

/// Feeds every single-bit flip of `msg`'s frame to a fresh decoder: nothing may come out, at least
/// one frame must be counted as dropped, and after a resync `0x00` the clean frame decodes.
fn check_bit_flips<T, const N: usize>(msg: &T) -> usize
where
    T: serde::Serialize + serde::de::DeserializeOwned + PartialEq + core::fmt::Debug,
{
    let good = frame_of(msg);
    let mut flips = 0;
    for bit in 0..good.len() * 8 {
        let mut bad = good.clone();
        bad[bit / 8] ^= 1 << (bit % 8);
        let mut dec = Decoder::<T, N>::new();
        let out: Vec<T> = dec.feed(&bad).collect();
        assert!(out.is_empty(), "bit {bit} of {msg:?} yielded {out:?}");
        let mut one_shot = bad.clone();
        assert!(decode::<T>(&mut one_shot).is_err(), "bit {bit} of {msg:?}");
        let mut resync = vec![0u8];
        resync.extend_from_slice(&good);
        let out: Vec<T> = dec.feed(&resync).collect();
        assert_eq!(out, vec![msg_clone(msg)], "resync after bit {bit}");
        assert!(dec.dropped() >= 1, "bit {bit}: nothing counted");
        assert_eq!(dec.stats().frames_ok, 1);
        flips += 1;
    }
    flips
}

fn msg_clone<T: serde::Serialize + serde::de::DeserializeOwned>(msg: &T) -> T {
    let mut f = frame_of(msg);
    decode(&mut f).unwrap()
}

#[test]
fn every_single_bit_flip_is_rejected() {
    let mut flips = 0;
    for msg in host_samples() {
        flips += check_bit_flips::<HostToMcu, HOST_TO_MCU_MAX_FRAME>(&msg);
    }
    for msg in mcu_samples() {
        flips += check_bit_flips::<McuToHost, MCU_TO_HOST_MAX_FRAME>(&msg);
    }
    // 10 + 14 sample frames of 7 to 100 bytes: several thousand distinct corruptions.
    assert!(flips > 4_000, "{flips}");
}

#[test]
fn garbage_between_frames_is_skipped_when_a_delimiter_precedes_the_next_frame() {
    let a = HostToMcu::Start;
    let b = host_samples()[5];
    let mut stream = frame_of(&a);
    // Garbage with zeros in it, then a resync 0x00 in front of the next frame.
    stream.extend_from_slice(&[0x55, 0x55, 0x00, 0xFF, 0x13, 0x00, 0x07, 0x07, 0x07]);
    stream.push(0x00);
    stream.extend(frame_of(&b));
    let mut dec = HostToMcuDecoder::new();
    let got: Vec<_> = dec.feed(&stream).collect();
    assert_eq!(got, vec![a, b]);
    // Three garbage frames: [55 55] (COBS), [FF 13] (COBS), [07 07 07] (COBS: block past end).
    assert_eq!(dec.stats().cobs_errors, 3);
    assert_eq!(dec.stats().frames_ok, 2);
}

#[test]
fn garbage_glued_to_a_frame_costs_that_frame_only() {
    // Without a delimiter between garbage and frame, the garbage becomes part of the frame: that
    // frame is dropped (counted) and the next one decodes.
    let msgs = host_samples();
    let mut stream = frame_of(&msgs[0]);
    stream.extend_from_slice(&[0x42, 0x17, 0x99]);
    stream.extend(frame_of(&msgs[1]));
    stream.extend(frame_of(&msgs[2]));
    let mut dec = HostToMcuDecoder::new();
    let got: Vec<_> = dec.feed(&stream).collect();
    assert_eq!(got, vec![msgs[0], msgs[2]]);
    assert_eq!(dec.dropped(), 1);
}

#[test]
fn a_frame_longer_than_n_is_counted_oversize_and_the_next_frame_decodes() {
    let mut dec = McuToHostDecoder::new();
    let mut stream = vec![0x33u8; MCU_TO_HOST_MAX_FRAME + 50];
    stream.push(0x00);
    // A real frame that is too long for this decoder: a host -> MCU Configure (114 > 60 bytes).
    stream.extend(frame_of(&host_samples()[1]));
    let next = mcu_samples()[1];
    stream.extend(frame_of(&next));
    let got: Vec<_> = stream
        .chunks(5)
        .flat_map(|c| dec.feed(c).collect::<Vec<_>>())
        .collect();
    assert_eq!(got, vec![next]);
    assert_eq!(dec.stats().oversize, 2);
    assert_eq!(dec.dropped(), 2);
}

#[test]
fn empty_frames_are_skipped_without_counting() {
    let msg = HostToMcu::Segment(Segment {
        index: 4,
        m_ki: 0.25,
        taught_distance_m: 1.5,
        rotation_rad: 0.0,
        last: false,
    });
    let mut stream = vec![0u8; 5];
    stream.extend(frame_of(&msg));
    stream.extend_from_slice(&[0, 0, 0]);
    stream.extend(frame_of(&msg));
    let mut dec = HostToMcuDecoder::new();
    assert_eq!(dec.feed(&stream).count(), 2);
    assert_eq!(
        dec.stats(),
        DecodeStats {
            frames_ok: 2,
            ..DecodeStats::default()
        }
    );
}

#[test]
fn foreign_and_unknown_messages_are_counted_as_unknown() {
    let mut dec = McuToHostDecoder::new();
    // Host -> MCU variants 4..6 have no McuToHost counterpart (it has 4 variants).
    let mut stream = frame_of(&HostToMcu::Start);
    stream.extend(frame_of(&HostToMcu::Heartbeat));
    stream.extend(frame_of(&mcu_samples()[0]));
    let got: Vec<_> = dec.feed(&stream).collect();
    assert_eq!(got, vec![mcu_samples()[0]]);
    assert_eq!(dec.stats().unknown_message, 2);
    assert_eq!(dec.stats().crc_errors, 0);
}

#[test]
fn starting_mid_frame_loses_only_the_partial_frame() {
    let msgs = mcu_samples();
    let stream: Vec<u8> = msgs.iter().flat_map(frame_of).collect();
    let first_len = frame_of(&msgs[0]).len();
    for start in 1..first_len - 1 {
        let mut dec = McuToHostDecoder::new();
        let got: Vec<_> = dec.feed(&stream[start..]).collect();
        assert_eq!(got[..], msgs[1..], "start {start}");
        assert_eq!(dec.dropped(), 1, "start {start}");
    }
}

#[test]
fn a_partly_consumed_feed_iterator_keeps_its_state() {
    let msgs = host_samples();
    let stream: Vec<u8> = msgs.iter().flat_map(frame_of).collect();
    let mut dec = HostToMcuDecoder::new();
    let first = dec.feed(&stream).next();
    assert_eq!(first, Some(msgs[0]));
    // The rest of the chunk was not consumed: feeding from the next frame continues cleanly.
    let n0 = frame_of(&msgs[0]).len();
    let rest: Vec<_> = dec.feed(&stream[n0..]).collect();
    assert_eq!(rest[..], msgs[1..]);
}
