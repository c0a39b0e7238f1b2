//! The plant port (UART1): the board's `Tick` packets carry the motor drivers' duties of each
//! tick, the plant's `Go` and `Run` packets the encoder counts, which land in the encoder registers
//! (`crate::wheels`) (vpf_protocol::plant_port).

use vpf_protocol::plant_port::{
    plant_packet_len, BoardPacket, PlantPacket, PlantPortError, MAX_LEN,
};

use crate::uart::UART1;

/// Assembles the plant's packets from the bytes of UART1.
pub struct PlantPort {
    buf: [u8; MAX_LEN],
    len: usize,
}

impl PlantPort {
    /// A port with nothing received.
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_LEN],
            len: 0,
        }
    }

    /// The next whole packet from the queued bytes, if any.
    pub fn poll(&mut self) -> Result<Option<PlantPacket>, PlantPortError> {
        loop {
            let need = match (self.buf.first(), self.buf.get(1), self.len) {
                (Some(&sync), Some(&kind), n) if n >= 2 => plant_packet_len(sync, kind)?,
                _ => 2,
            };
            if self.len >= need {
                let packet = PlantPacket::decode(self.buf.get(..need).unwrap_or(&[]))?;
                self.len = 0;
                if let PlantPacket::Go {
                    left_count,
                    right_count,
                    ..
                }
                | PlantPacket::Run {
                    left_count,
                    right_count,
                } = packet
                {
                    crate::wheels::LEFT.set_count(left_count);
                    crate::wheels::RIGHT.set_count(right_count);
                }
                return Ok(Some(packet));
            }
            let Some(dst) = self.buf.get_mut(self.len..need) else {
                return Err(PlantPortError::Short);
            };
            let (n, _) = UART1.drain(dst);
            if n == 0 {
                return Ok(None);
            }
            self.len += n;
        }
    }

    /// Writes one packet.
    pub fn send(&self, packet: &BoardPacket) {
        let mut out = [0u8; MAX_LEN];
        let n = packet.encode(&mut out);
        UART1.send(out.get(..n).unwrap_or(&[]));
    }
}
