//! A digest of a configuration, so a host that reconnects can tell whether the MCU still runs
//! the configuration it would send (and resume) or another one (and configure anew).

use postcard::experimental::max_size::MaxSize;

use crate::crc32;
use crate::messages::ControlParams;

/// CRC-32/ISO-HDLC (the frame CRC) of the postcard encoding of `params`; never 0, which
/// [`HelloAck::params_digest`](crate::HelloAck::params_digest) uses for "not configured".
pub fn params_digest(params: &ControlParams) -> u32 {
    let mut buf = [0u8; ControlParams::POSTCARD_MAX_SIZE];
    let digest = match postcard::to_slice(params, &mut buf) {
        Ok(bytes) => crc32::checksum(bytes),
        // Cannot happen: the buffer holds the largest encoding. Still a usable, stable value.
        Err(_) => u32::MAX,
    };
    digest.max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digest_tells_configurations_apart_and_is_stable() {
        let a = ControlParams::default();
        let mut b = a;
        b.k_times_tau += 0.5;
        assert_eq!(params_digest(&a), params_digest(&a));
        assert_ne!(params_digest(&a), params_digest(&b));
        assert_ne!(params_digest(&a), 0);
    }
}
