//! A recording (`.rrd`) as the viewer's scene: the handwheel library reads the run's
//! parameters and signal rows (`edges::recording::read_recording`) and rebuilds the
//! protocol's `Meta` and `Frame`s exactly as a replay does; they pass through the same JSON
//! the page receives, so both builds parse one format.

use std::path::Path;

use handwheel::edges::protocol::{frame_from_signals, meta, signal_names};
use handwheel::edges::recording::read_recording;
use handwheel::model::Model;

use crate::scene::input::{SceneFrame, SceneMeta};
use crate::ViewerError;

/// The scene of every frame of the recording at `path`.
pub fn load(path: &Path) -> Result<(SceneMeta, Vec<SceneFrame>), ViewerError> {
    if !path.is_file() {
        return Err(ViewerError::invalid(
            "recording",
            format!("{}: no such file (a .rrd written by handwheel)", path.display()),
        ));
    }
    let model = Model::paper().map_err(|e| ViewerError::Io(format!("the paper's model: {e}")))?;
    let names = signal_names(&model);
    let run = read_recording(path, &names).map_err(|e| ViewerError::invalid("recording", e.to_string()))?;
    if run.rows.is_empty() {
        return Err(ViewerError::invalid(
            "recording",
            format!("{}: no frames", path.display()),
        ));
    }
    let to_json = |v: serde_json::Result<String>| v.map_err(|e| ViewerError::Io(e.to_string()));
    let meta_json = to_json(serde_json::to_string(&meta(&model, &run.params, run.rows.len())))?;
    let scene_meta = SceneMeta::from_json(&meta_json)?;
    let frames = run
        .rows
        .iter()
        .map(|row| {
            let json = to_json(serde_json::to_string(&frame_from_signals(
                &model,
                &run.params,
                row,
            )))?;
            SceneFrame::from_json(&json)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((scene_meta, frames))
}
