//! [`ImageLoop`]: `vpf run` from a visual memory and an image sequence, against a real
//! controller behind a byte link, in wall-clock time (method.md §11).
//!
//! The plan comes from the memory ([`plan_segments`]), from the key image the first image is
//! most similar to ([`localise`]). The images are the camera: image k is due k periods after the
//! controller started; each is measured by the replay front end ([`ReplayFrontEnd`]) against the
//! controller's target (and near the end of a segment against the next one) and sent after the
//! processing latency. An image that comes due while an older one is still unprocessed replaces
//! it (the older is skipped and counted), as a live camera's frames would. When the images run
//! out the loop sends `Stop` and waits for the standstill telemetry.
//!
//! A recorded sequence does not change with the wheels: the run is a bench test of the host, the
//! link and the controller on real images (a camera on the robot closes the loop).

use super::controller_link::{ControllerLink, LiveRun};
use super::{LiveEnd, LiveError, LiveProgress};
use crate::camera::Camera;
use crate::link::ByteLink;
use crate::memory::replay::{localise, ReplayFrontEnd, ReplayOptions, TrackingFigures};
use crate::memory::VisualMemory;
use crate::vision::image_files::read_gray;
use crate::vision::measure::{unmeasured, EstimatorConfig};
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;
use vpf_protocol::{ControlParams, Segment};

/// What the image loop is given.
pub struct ImageRunSetup<'a> {
    /// The visual memory replayed.
    pub memory: &'a VisualMemory,
    /// Its camera.
    pub camera: Camera,
    /// The controller's parameters.
    pub params: ControlParams,
    /// The plan streamed: the memory's segments from `start_key` on.
    pub segments: Vec<Segment>,
    /// The key image the replay starts from (its first target is the next one).
    pub start_key: usize,
    /// The estimator from pixels.
    pub estimator: EstimatorConfig,
    /// The front end's settings.
    pub replay: ReplayOptions,
    /// The images, in order.
    pub images: Vec<PathBuf>,
    /// Time between two images [us].
    pub period_us: u64,
    /// Processing latency before a measurement is sent [us].
    pub latency_us: u64,
    /// The run ends at the latest after this [us].
    pub limit_us: u64,
}

/// The key image the first of `images` is most similar to, where the replay starts; at most the
/// last-but-one key (a segment must lie ahead). An unreadable first image is an error naming it.
pub fn start_key(
    memory: &VisualMemory,
    camera: &Camera,
    images: &[PathBuf],
) -> Result<usize, String> {
    let Some(first) = images.first() else {
        return Err("no images".into());
    };
    let image = read_gray(first, (camera.width_px(), camera.height_px()))?;
    Ok(localise(memory, &image)
        .unwrap_or(0)
        .min(memory.keys.len().saturating_sub(2)))
}

/// The summary of a run from images (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ImageSummary {
    /// How the run ended.
    pub end: LiveEnd,
    /// Key images of the memory, key 0 included.
    pub key_images_total: usize,
    /// The key image the replay started from (initial localisation).
    pub start_key: usize,
    /// The highest key image the controller targeted (past the last one it reports no target).
    pub last_target: u16,
    /// Switches the telemetry showed (a new target).
    pub switches: u64,
    /// Images in the sequence.
    pub images: usize,
    /// Images measured.
    pub frames_measured: u64,
    /// Measurements sent valid.
    pub frames_valid: u64,
    /// Measurements of the next target sent as well.
    pub next_target_frames: u64,
    /// Images skipped: another came due before they were processed.
    pub frames_skipped: u64,
    /// Images that could not be read (sent as "nothing measured").
    pub images_unreadable: u64,
    /// The first unreadable image's error.
    pub first_image_error: Option<String>,
    /// Mean inliers of the valid measurements against the current target.
    pub mean_inliers: f64,
    /// Fewest inliers of a valid measurement.
    pub min_inliers: u16,
    /// Features lost, summed over the frames.
    pub features_lost: u64,
    /// Re-anchorings of the trackers against their key images.
    pub reanchors: u64,
    /// Frames with too few tracks.
    pub frames_few_tracks: u64,
    /// Time from the first to the last telemetry frame [s].
    pub duration_s: f64,
    /// Telemetry frames the host decoded.
    pub telemetry_frames: u64,
    /// Frames the host's decoder dropped.
    pub frames_dropped: u32,
    /// Frames the host sent.
    pub frames_sent: u64,
    /// Fault messages the controller sent, in order.
    pub faults: Vec<String>,
}

/// One run from images over the link `L`.
pub struct ImageLoop<'a, L: ByteLink> {
    ctl: ControllerLink<'a, L>,
    front: ReplayFrontEnd<'a>,
    keys: usize,
    size: (u32, u32),
    images: Vec<PathBuf>,
    period_us: u64,
    start_key: usize,
    /// When the controller started (image 0 is due then) [us].
    t0_us: Option<u64>,
    next_image: usize,
    images_ended: bool,
    last_target: Option<u16>,
    highest_target: u16,
    switches: u64,
    measured: u64,
    valid: u64,
    next_frames: u64,
    skipped: u64,
    unreadable: u64,
    first_image_error: Option<String>,
    inliers_sum: u64,
    inliers_n: u64,
    inliers_min: u16,
    first_telemetry_us: Option<u64>,
    last_telemetry_us: u64,
}

impl<'a, L: ByteLink> ImageLoop<'a, L> {
    /// Opens the session over `link` for `setup`; the clock starts here.
    pub fn new(setup: ImageRunSetup<'a>, link: L) -> Result<Self, LiveError> {
        let ctl = ControllerLink::open(
            setup.params,
            setup.segments,
            link,
            setup.latency_us,
            setup.limit_us,
        )?;
        let size = (setup.camera.width_px(), setup.camera.height_px());
        Ok(Self {
            ctl,
            front: ReplayFrontEnd::new(setup.memory, setup.camera, setup.estimator, setup.replay),
            keys: setup.memory.keys.len(),
            size,
            images: setup.images,
            period_us: setup.period_us.max(1),
            start_key: setup.start_key,
            t0_us: None,
            next_image: 0,
            images_ended: false,
            last_target: None,
            highest_target: 0,
            switches: 0,
            measured: 0,
            valid: 0,
            next_frames: 0,
            skipped: 0,
            unreadable: 0,
            first_image_error: None,
            inliers_sum: 0,
            inliers_n: 0,
            inliers_min: u16::MAX,
            first_telemetry_us: None,
            last_telemetry_us: 0,
        })
    }

    /// Writes every telemetry frame to `out` as CSV.
    pub fn log_telemetry(&mut self, out: Box<dyn Write + 'a>) -> Result<(), LiveError> {
        self.ctl.log_telemetry(out)
    }

    /// Changes how long the session set-up may take.
    pub fn set_handshake_timeout_us(&mut self, timeout_us: u64) {
        self.ctl.set_handshake_timeout_us(timeout_us);
    }

    /// One pass of the loop at the current time; `Some` when the run has ended.
    pub fn step(&mut self) -> Result<Option<LiveEnd>, LiveError> {
        let now_us = self.ctl.now_us();
        let fresh = self.ctl.poll(now_us)?;
        if let Some(t) = fresh {
            self.first_telemetry_us.get_or_insert(now_us);
            self.last_telemetry_us = now_us;
            if self.last_target.replace(t.target_index) != Some(t.target_index) {
                self.switches += u64::from(self.highest_target > 0);
            }
            if usize::from(t.target_index) < self.keys {
                self.highest_target = self.highest_target.max(t.target_index);
            }
        }
        match self.ctl.end(now_us, fresh)? {
            Some(LiveEnd::StoppedOnRequest) if self.images_ended => {
                return Ok(Some(LiveEnd::ImagesEnded))
            }
            Some(end) => return Ok(Some(end)),
            None => {}
        }
        self.image_frame(now_us);
        self.valid += self.ctl.send_due(now_us)?;
        Ok(None)
    }

    /// The newest image due, measured against the controller's target; at the end of the
    /// images, a stop.
    fn image_frame(&mut self, now_us: u64) {
        let Some(target) = self.ctl.measuring_target(self.keys) else {
            return;
        };
        let t0_us = *self.t0_us.get_or_insert(now_us);
        let due = usize::try_from((now_us - t0_us) / self.period_us).unwrap_or(usize::MAX);
        if due < self.next_image || self.images_ended {
            return;
        }
        let Some(path) = self.images.get(due) else {
            self.images_ended = true;
            self.ctl.request_stop();
            return;
        };
        self.skipped += (due - self.next_image) as u64;
        self.next_image = due + 1;
        self.measured += 1;
        match read_gray(path, self.size) {
            Ok(image) => {
                let f = self.front.frame(target, &image);
                if f.measurement.flags.is_valid() {
                    self.inliers_sum += u64::from(f.measurement.inliers);
                    self.inliers_n += 1;
                    self.inliers_min = self.inliers_min.min(f.measurement.inliers);
                }
                self.ctl.queue(now_us, f.measurement);
                if let Some(next) = f.next {
                    self.next_frames += 1;
                    self.ctl.queue(now_us, next);
                }
            }
            Err(e) => {
                self.unreadable += 1;
                self.first_image_error.get_or_insert(e);
                self.ctl.queue(now_us, unmeasured(target));
            }
        }
    }

    /// Steps until the run ends; a stop is requested as soon as `stop_requested` turns true.
    pub fn run(
        &mut self,
        stop_requested: &std::sync::atomic::AtomicBool,
        on_progress: impl FnMut(&LiveProgress),
    ) -> Result<LiveEnd, LiveError> {
        super::controller_link::run_until_end(self, stop_requested, on_progress)
    }

    /// The tracking figures so far.
    pub fn tracking(&self) -> TrackingFigures {
        self.front.figures()
    }

    /// The run's summary; flushes the telemetry log.
    pub fn finish(mut self, end: LiveEnd) -> Result<ImageSummary, LiveError> {
        self.ctl.finish_log()?;
        let tracking = self.front.figures();
        let session = self.ctl.session();
        Ok(ImageSummary {
            end,
            key_images_total: self.keys,
            start_key: self.start_key,
            last_target: self.highest_target,
            switches: self.switches,
            images: self.images.len(),
            frames_measured: self.measured,
            frames_valid: self.valid,
            next_target_frames: self.next_frames,
            frames_skipped: self.skipped,
            images_unreadable: self.unreadable,
            first_image_error: self.first_image_error.clone(),
            mean_inliers: if self.inliers_n == 0 {
                0.0
            } else {
                self.inliers_sum as f64 / self.inliers_n as f64
            },
            min_inliers: if self.inliers_min == u16::MAX {
                0
            } else {
                self.inliers_min
            },
            features_lost: tracking.features_lost,
            reanchors: tracking.reanchors,
            frames_few_tracks: tracking.frames_few_tracks,
            duration_s: self
                .first_telemetry_us
                .map_or(0.0, |t| (self.last_telemetry_us - t) as f64 * 1e-6),
            telemetry_frames: self.ctl.telemetry_frames(),
            frames_dropped: session.frames_dropped(),
            frames_sent: session.frames_sent(),
            faults: self.ctl.faults_text(),
        })
    }
}

impl<L: ByteLink> LiveRun for ImageLoop<'_, L> {
    fn step(&mut self) -> Result<Option<LiveEnd>, LiveError> {
        ImageLoop::step(self)
    }
    fn request_stop(&mut self) {
        self.ctl.request_stop();
    }
    fn progress(&self) -> LiveProgress {
        self.ctl.progress(self.keys)
    }
    fn telemetry_frames(&self) -> u64 {
        self.ctl.telemetry_frames()
    }
}
