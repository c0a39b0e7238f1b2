//! The closed-loop simulator: a taught path and a scene, key images rendered at teach time, the
//! camera and the host estimator running at their own rate, the real firmware controller behind a
//! simulated serial link, and a unicycle plant.
//!
//! * [`path`]: the taught path (primitives or a polyline), closest point, key placement.
//! * [`scene`]: the 3D points the camera sees.
//! * [`plant`]: the robot (unicycle (1) on two wheels turned by their motors).
//! * [`motor`]: the wheel motors and encoders (`[motor]`), one model for the simulator and the HIL rig.
//! * [`sim_board`]: the firmware node on a board with motor drivers, encoders and the wheel speed loop.
//! * [`metrics`]: ground-truth errors and `metrics.json`.
//! * [`trajectory`]: the per-tick records and `trajectory.csv`.
//! * [`tick_stats`]: the tick figures of `metrics.json`, computed online.
//! * [`record_stream`]: the records of a streamed run: `trajectory.csv` as it goes, a decimated
//!   series for the plots.
//! * [`reach`]: which key images the robot reached, and the completion rule.
//! * [`accounting`]: bytes and frames of the link per direction, the fate of every camera frame.
//! * [`link_faults`]: what the link outages did (stop, standstill, resume) and the faults reported.
//! * [`plots`]: SVG figures of a run and of a noise sweep.
//! * [`scenario`]: TOML scenario files, their sections and the built-ins.
//! * [`world`]: a scenario with every part built, shared by many runs.
//! * [`render`]: synthetic images from a true pose, with pixel noise.
//! * [`teach`]: key images, the teach odometry and the plan (m_ki per segment).
//! * [`teach_pixels`]: the teach drive rendered, the visual memory taught from it, its plan.
//! * [`pixel_setup`]: the set-up of a pixels-mode run (teach, estimator, initial localisation).
//! * [`pixels`]: the camera of the pixels mode: rendered frames through the replay front end.
//! * [`measure`]: the host estimator of one frame -> a protocol measurement.
//! * [`vision_faults`]: occlusions and lost points applied to the camera frames.
//! * [`stop_metrics`]: the stops for lost measurements and the resumes, in `metrics.json`.
//! * [`mcu`]: the MCU step behind the link (the firmware node, or an emulated board).
//! * [`closed_loop`]: camera, host, link, MCU and plant advanced by one event clock.
//! * [`restarts`]: the host restarts and MCU resets of a run, and the session counters.
//! * [`recorder`]: the tick records, switches, key approaches and frame fates of a run.
//! * [`switch_metrics`]: the switch figures of a run (counts by cause, along-path errors).
//! * [`switch_plot`]: the switch plot of a run.
//! * [`run`]: the set-up and the closed loop of one run.
//! * [`montecarlo`]: many seeds and noise levels in parallel, summaries.
//! * [`output`]: the files a run or a Monte Carlo writes.

pub mod accounting;
pub mod closed_loop;
pub mod error;
pub mod estimator_figures;
pub mod frame_log;
pub mod link_faults;
pub mod mcu;
pub mod measure;
pub mod metrics;
pub mod montecarlo;
pub mod motor;
pub mod output;
pub mod path;
pub mod pixel_setup;
pub mod pixels;
pub mod plant;
pub mod plots;
pub mod pose;
pub mod reach;
pub mod record_stream;
pub mod recorder;
pub mod render;
pub mod resource_metrics;
pub mod restarts;
pub mod run;
pub mod scenario;
pub mod scene;
pub mod sim_board;
pub mod stop_metrics;
pub mod switch_metrics;
pub mod switch_plot;
pub mod teach;
pub mod teach_pixels;
pub mod tick_stats;
pub mod trajectory;
pub mod vision_faults;
pub mod world;

pub use error::SimError;
pub use pose::{wrap_angle, Pose};
