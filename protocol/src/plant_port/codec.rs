//! Encoding and decoding of the plant-port packets: little-endian fields in a fixed order.

use super::*;

/// Writes little-endian fields into a fixed buffer.
struct Writer<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl Writer<'_> {
    fn put(&mut self, bytes: &[u8]) {
        if let Some(dst) = self.buf.get_mut(self.at..self.at + bytes.len()) {
            dst.copy_from_slice(bytes);
        }
        self.at += bytes.len();
    }
}

/// Reads little-endian fields from a packet.
struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], PlantPortError> {
        let mut out = [0u8; N];
        let src = self
            .buf
            .get(self.at..self.at + N)
            .ok_or(PlantPortError::Short)?;
        out.copy_from_slice(src);
        self.at += N;
        Ok(out)
    }
    fn u8(&mut self) -> Result<u8, PlantPortError> {
        Ok(self.take::<1>()?[0])
    }
    fn u16(&mut self) -> Result<u16, PlantPortError> {
        Ok(u16::from_le_bytes(self.take()?))
    }
    fn u32(&mut self) -> Result<u32, PlantPortError> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    fn i32(&mut self) -> Result<i32, PlantPortError> {
        Ok(i32::from_le_bytes(self.take()?))
    }
    fn u64(&mut self) -> Result<u64, PlantPortError> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    fn f32(&mut self) -> Result<f32, PlantPortError> {
        Ok(f32::from_le_bytes(self.take()?))
    }
}

impl BoardPacket {
    /// Writes the packet into `out` (at least [`MAX_LEN`] bytes) and returns its length.
    pub fn encode(&self, out: &mut [u8; MAX_LEN]) -> usize {
        let mut w = Writer { buf: out, at: 0 };
        match self {
            Self::Tick(t) => {
                w.put(&[SYNC, b'T']);
                w.put(&t.tick.to_le_bytes());
                w.put(&t.time_us.to_le_bytes());
                w.put(&t.left_radps.to_le_bytes());
                w.put(&t.right_radps.to_le_bytes());
                w.put(&t.left_duty.to_le_bytes());
                w.put(&t.right_duty.to_le_bytes());
                w.put(&t.odometry_m.to_le_bytes());
                let p = &t.probe;
                w.put(&[p.state]);
                w.put(&p.target_index.to_le_bytes());
                w.put(&[u8::from(p.switched)]);
                for x in [
                    p.v_law_mps,
                    p.omega_law_radps,
                    p.omega_t_radps,
                    p.m_d,
                    p.v_mps,
                    p.omega_radps,
                ] {
                    w.put(&x.to_le_bytes());
                }
                w.put(&t.host_tx_total.to_le_bytes());
                w.put(&t.tick_systick_counts.to_le_bytes());
            }
            Self::RxAck(a) => {
                w.put(&[SYNC, b'A']);
                for x in [
                    a.host_rx_total,
                    a.frames_ok,
                    a.frames_dropped,
                    a.used,
                    a.not_running,
                    a.other_target,
                    a.old,
                    a.stale,
                    a.invalid,
                    a.crc_errors,
                    a.cobs_errors,
                    a.unknown_message,
                    a.systick_counts,
                ] {
                    w.put(&x.to_le_bytes());
                }
            }
            Self::MotorsOff(f) => w.put(&[SYNC, b'Z', f.code()]),
            Self::Duty {
                left_duty,
                right_duty,
            } => {
                w.put(&[SYNC, b'D']);
                w.put(&left_duty.to_le_bytes());
                w.put(&right_duty.to_le_bytes());
            }
        }
        w.at
    }

    /// The packet in `bytes` (one whole packet).
    pub fn decode(bytes: &[u8]) -> Result<Self, PlantPortError> {
        let mut r = Reader { buf: bytes, at: 0 };
        let (sync, kind) = (r.u8()?, r.u8()?);
        board_packet_len(sync, kind)?;
        match kind {
            b'T' => {
                let tick = r.u32()?;
                let time_us = r.u64()?;
                let left_radps = r.f32()?;
                let right_radps = r.f32()?;
                let left_duty = r.f32()?;
                let right_duty = r.f32()?;
                let odometry_m = r.f32()?;
                let state = r.u8()?;
                let target_index = r.u16()?;
                let switched = r.u8()? != 0;
                let probe = TickProbe {
                    state,
                    target_index,
                    switched,
                    v_law_mps: r.f32()?,
                    omega_law_radps: r.f32()?,
                    omega_t_radps: r.f32()?,
                    m_d: r.f32()?,
                    v_mps: r.f32()?,
                    omega_radps: r.f32()?,
                };
                Ok(Self::Tick(TickReport {
                    tick,
                    time_us,
                    left_radps,
                    right_radps,
                    left_duty,
                    right_duty,
                    odometry_m,
                    probe,
                    host_tx_total: r.u32()?,
                    tick_systick_counts: r.u32()?,
                }))
            }
            b'A' => Ok(Self::RxAck(RxAckReport {
                host_rx_total: r.u32()?,
                frames_ok: r.u32()?,
                frames_dropped: r.u32()?,
                used: r.u32()?,
                not_running: r.u32()?,
                other_target: r.u32()?,
                old: r.u32()?,
                stale: r.u32()?,
                invalid: r.u32()?,
                crc_errors: r.u32()?,
                cobs_errors: r.u32()?,
                unknown_message: r.u32()?,
                systick_counts: r.u32()?,
            })),
            b'D' => Ok(Self::Duty {
                left_duty: r.f32()?,
                right_duty: r.f32()?,
            }),
            _ => {
                let code = r.u8()?;
                FaultPath::from_code(code)
                    .map(Self::MotorsOff)
                    .ok_or(PlantPortError::UnknownFault(code))
            }
        }
    }
}

impl PlantPacket {
    /// Writes the packet into `out` and returns its length.
    pub fn encode(&self, out: &mut [u8; MAX_LEN]) -> usize {
        let mut w = Writer { buf: out, at: 0 };
        match self {
            Self::Go {
                left_count,
                right_count,
                host_tx_total,
            } => {
                w.put(&[SYNC, b'G']);
                w.put(&left_count.to_le_bytes());
                w.put(&right_count.to_le_bytes());
                w.put(&host_tx_total.to_le_bytes());
            }
            Self::Run {
                left_count,
                right_count,
            } => {
                w.put(&[SYNC, b'R']);
                w.put(&left_count.to_le_bytes());
                w.put(&right_count.to_le_bytes());
            }
            Self::Expect { host_tx_total } => {
                w.put(&[SYNC, b'E']);
                w.put(&host_tx_total.to_le_bytes());
            }
            Self::Inject(f) => w.put(&[SYNC, b'P', f.code()]),
        }
        w.at
    }

    /// The packet in `bytes` (one whole packet).
    pub fn decode(bytes: &[u8]) -> Result<Self, PlantPortError> {
        let mut r = Reader { buf: bytes, at: 0 };
        let (sync, kind) = (r.u8()?, r.u8()?);
        plant_packet_len(sync, kind)?;
        if kind == b'G' {
            Ok(Self::Go {
                left_count: r.i32()?,
                right_count: r.i32()?,
                host_tx_total: r.u32()?,
            })
        } else if kind == b'R' {
            Ok(Self::Run {
                left_count: r.i32()?,
                right_count: r.i32()?,
            })
        } else if kind == b'E' {
            Ok(Self::Expect {
                host_tx_total: r.u32()?,
            })
        } else {
            let code = r.u8()?;
            FaultPath::from_code(code)
                .map(Self::Inject)
                .ok_or(PlantPortError::UnknownFault(code))
        }
    }
}
