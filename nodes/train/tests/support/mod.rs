//! Checks shared by the trainer's test files.

use auv_policy::{Model, Recurrent};
use auv_train::Trainer;
use auv_train::lstm_net::LstmState;
use burn::prelude::*;
use std::path::Path;

/// The largest difference between the exported LSTM model at `path`, run step by step
/// in tract with its state, and the trainer's burn network, over `steps` steps of
/// made-up inputs: action mean, value and the new state.
pub fn lstm_export_gap(t: &Trainer, path: &Path, steps: usize) -> f32 {
    let mut model = Model::load(path).unwrap();
    assert!(model.meta().recurrent());
    let net = t.lstm_net().unwrap().valid();
    let s = net.sizes();
    assert_eq!(model.meta().hidden, s.lstm);
    let d = Device::flex();
    let mut recurrent = Recurrent::zeros(model.meta());
    let mut state = LstmState::zeros(1, s.lstm, &d);
    let mut worst = 0.0f32;
    for k in 0..steps {
        let sensor: Vec<f32> = (0..s.sensor.row_len())
            .map(|i| ((i * 31 + k * 17) % 97) as f32 / 96.0)
            .collect();
        let motion: Vec<f32> = (0..s.motion)
            .map(|i| ((i * 5 + k * 3) % 13) as f32 * 0.25 - 1.5)
            .collect();
        let o = model.run(&sensor, &motion, &mut recurrent).unwrap();
        let (h, next) = net.forward_sequences(
            Tensor::from_data(TensorData::new(sensor, [1, s.sensor.row_len()]), &d),
            Tensor::from_data(TensorData::new(motion, [1, s.motion]), &d),
            state,
            &[false],
        );
        state = next;
        let floats = |t: Tensor<2>| t.into_data().try_to_vec::<f32>().unwrap();
        let value = h.value.into_data().try_to_vec::<f32>().unwrap();
        let (mean, hs, cs) = (
            floats(h.mean),
            floats(state.h.clone()),
            floats(state.c.clone()),
        );
        for (a, b) in o
            .action_mean
            .iter()
            .zip(&mean)
            .chain(recurrent.h.iter().zip(&hs))
            .chain(recurrent.c.iter().zip(&cs))
        {
            worst = worst.max((a - b).abs());
        }
        worst = worst.max((o.value - value[0]).abs());
    }
    worst
}

/// Resumes the run in `out` and checks that its export is, byte for byte, the model
/// at `exported` that the run wrote before it stopped; the resumed trainer.
pub fn resume_exporting(out: &Path, exported: &Path) -> Trainer {
    let r = Trainer::resume(out).unwrap();
    let again = out.join("resumed.onnx");
    r.export(&again).unwrap();
    assert_eq!(
        std::fs::read(exported).unwrap(),
        std::fs::read(&again).unwrap()
    );
    r
}
