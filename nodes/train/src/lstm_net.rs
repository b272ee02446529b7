//! The recurrent actor-critic (paper Fig. 7): a sensor encoder (the DQN convolutions
//! and a 512-wide layer for the pipeline task's grey frame, one layer for a sonar
//! scan), an LSTM carrying what earlier steps showed, a motion encoder reading the
//! motion vector, and the three concatenated into one shared layer read by the policy
//! head (Gaussian mean, state-independent log-std) and the value head. The LSTM's
//! gates are stored in ONNX's order (input, output, forget, cell), so the export
//! copies them as they are.

use crate::net::{Heads, log_std, orthogonal};
use burn::module::{Module, Param};
use burn::nn::conv::Conv2d;
use burn::nn::{Linear, PaddingConfig2d};
use burn::prelude::*;
use burn::tensor::activation::{relu, sigmoid};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

/// The convolutions: (output channels, kernel, stride), as DQN's.
pub const CONVS: [(usize, usize, usize); 3] = [(32, 8, 4), (64, 4, 2), (64, 3, 1)];
/// Width of the image encoder's fully connected layer.
pub const CNN_FEATURES: usize = 512;

/// What the sensor encoder reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorShape {
    /// A grey frame, px.
    Frame { width: usize, height: usize },
    /// A vector (a sonar scan) of this length.
    Vector(usize),
}

impl SensorShape {
    /// Output size (height, width) of each convolution for a frame, or None when the
    /// frame is too small for them (or the input is a vector).
    pub fn conv_outputs(&self) -> Option<[(usize, usize); 3]> {
        let SensorShape::Frame { width, height } = *self else {
            return None;
        };
        let mut hw = (height, width);
        let mut out = [(0, 0); 3];
        for (o, &(_, k, s)) in out.iter_mut().zip(&CONVS) {
            if hw.0 < k || hw.1 < k {
                return None;
            }
            hw = ((hw.0 - k) / s + 1, (hw.1 - k) / s + 1);
            *o = hw;
        }
        Some(out)
    }

    /// Length of one flattened input row.
    pub fn row_len(&self) -> usize {
        match *self {
            SensorShape::Frame { width, height } => width * height,
            SensorShape::Vector(n) => n,
        }
    }
}

/// Input and layer sizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LstmSizes {
    pub sensor: SensorShape,
    pub motion: usize,
    /// LSTM state size.
    pub lstm: usize,
    /// Width of the motion encoder and of the shared layer (and of a vector's
    /// sensor encoder).
    pub hidden: usize,
    pub actions: usize,
}

impl LstmSizes {
    /// Width of the sensor encoder's output, the LSTM's input.
    pub fn features(&self) -> usize {
        match self.sensor {
            SensorShape::Frame { .. } => CNN_FEATURES,
            SensorShape::Vector(_) => self.hidden,
        }
    }
}

/// The LSTM's hidden and cell state, [N, lstm] each.
#[derive(Debug, Clone)]
pub struct LstmState {
    pub h: Tensor<2>,
    pub c: Tensor<2>,
}

impl LstmState {
    pub fn zeros(n: usize, size: usize, device: &Device) -> LstmState {
        LstmState {
            h: Tensor::zeros([n, size], device),
            c: Tensor::zeros([n, size], device),
        }
    }
}

/// The DQN image encoder: three convolutions, then a fully connected layer.
#[derive(Module, Debug)]
pub struct Cnn {
    pub conv1: Conv2d,
    pub conv2: Conv2d,
    pub conv3: Conv2d,
    pub fc: Linear,
    /// The input frame, px (not learned).
    pub width: usize,
    pub height: usize,
}

impl Cnn {
    /// The convolutions in order.
    pub fn convs(&self) -> [&Conv2d; 3] {
        [&self.conv1, &self.conv2, &self.conv3]
    }
}

/// The sensor encoder, its output rectified. A network holds one, so the CNN variant's
/// size is not worth boxing.
#[allow(clippy::large_enum_variant)]
#[derive(Module, Debug)]
pub enum SensorEncoder {
    Cnn(Cnn),
    /// One layer on the vector.
    Mlp(Linear),
}

/// The recurrent actor-critic.
#[derive(Module, Debug)]
pub struct LstmNet {
    pub sensor_encoder: SensorEncoder,
    /// x W + b of the four gates, [features, 4 lstm] (ONNX's W transposed, bias Wb).
    pub lstm_input: Linear,
    /// h R + b of the four gates, [lstm, 4 lstm] (ONNX's R transposed, bias Rb).
    pub lstm_hidden: Linear,
    pub motion_encoder: Linear,
    pub shared: Linear,
    pub policy_mean: Linear,
    pub value_out: Linear,
    pub log_std: Param<Tensor<1>>,
}

fn tensor<const D: usize>(data: Vec<f64>, shape: [usize; D], device: &Device) -> Tensor<D> {
    let data: Vec<f32> = data.into_iter().map(|v| v as f32).collect();
    Tensor::from_data(TensorData::new(data, shape), device)
}

/// A linear layer y = x W + b, W [input, output] orthogonal (gain), b = `bias`.
fn linear(
    input: usize,
    output: usize,
    gain: f64,
    bias: Vec<f64>,
    rng: &mut Pcg64Mcg,
    device: &Device,
) -> Linear {
    let w = orthogonal(output, input, gain, rng);
    let mut t = vec![0.0; input * output];
    for o in 0..output {
        for i in 0..input {
            t[i * output + o] = w[o * input + i];
        }
    }
    Linear {
        weight: Param::from_tensor(tensor(t, [input, output], device)),
        bias: Some(Param::from_tensor(tensor(bias, [output], device))),
    }
}

/// A valid-padding convolution, weights [out, in, k, k] orthogonal over the
/// flattened [in, k, k] (as PyTorch's orthogonal_), zero bias.
fn conv(
    input: usize,
    (out, k, s): (usize, usize, usize),
    rng: &mut Pcg64Mcg,
    device: &Device,
) -> Conv2d {
    let w = orthogonal(out, input * k * k, std::f64::consts::SQRT_2, rng);
    Conv2d {
        weight: Param::from_tensor(tensor(w, [out, input, k, k], device)),
        bias: Some(Param::from_tensor(Tensor::zeros([out], device))),
        stride: [s, s],
        kernel_size: [k, k],
        dilation: [1, 1],
        groups: 1,
        padding: PaddingConfig2d::Valid,
    }
}

impl LstmNet {
    /// A new network, seeded: convolutions and hidden layers gain sqrt(2), the LSTM
    /// gain 1 with forget-gate bias 1, the mean head 0.01, the value head 1. Panics
    /// on a frame too small for the convolutions (the config check refuses it).
    pub fn new(sizes: LstmSizes, init_log_std: f64, seed: u64, device: &Device) -> LstmNet {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let g = std::f64::consts::SQRT_2;
        let (l, h, f) = (sizes.lstm, sizes.hidden, sizes.features());
        let zeros = |n: usize| vec![0.0; n];
        let mut gate_bias = zeros(4 * l);
        gate_bias[2 * l..3 * l].fill(1.0);
        let sensor_encoder = match sizes.sensor {
            SensorShape::Frame { width, height } => {
                let (ch, hw) = (
                    CONVS[2].0,
                    sizes.sensor.conv_outputs().expect("frame checked")[2],
                );
                SensorEncoder::Cnn(Cnn {
                    conv1: conv(1, CONVS[0], &mut rng, device),
                    conv2: conv(CONVS[0].0, CONVS[1], &mut rng, device),
                    conv3: conv(CONVS[1].0, CONVS[2], &mut rng, device),
                    fc: linear(ch * hw.0 * hw.1, f, g, zeros(f), &mut rng, device),
                    width,
                    height,
                })
            }
            SensorShape::Vector(n) => {
                SensorEncoder::Mlp(linear(n, f, g, zeros(f), &mut rng, device))
            }
        };
        LstmNet {
            sensor_encoder,
            lstm_input: linear(f, 4 * l, 1.0, gate_bias, &mut rng, device),
            lstm_hidden: linear(l, 4 * l, 1.0, zeros(4 * l), &mut rng, device),
            motion_encoder: linear(sizes.motion, h, g, zeros(h), &mut rng, device),
            shared: linear(f + l + h, h, g, zeros(h), &mut rng, device),
            policy_mean: linear(
                h,
                sizes.actions,
                0.01,
                zeros(sizes.actions),
                &mut rng,
                device,
            ),
            value_out: linear(h, 1, 1.0, zeros(1), &mut rng, device),
            log_std: log_std(sizes.actions, init_log_std, device),
        }
    }

    /// Appends `inputs` motion inputs whose weights start at zero, so the network
    /// computes what it did until training gives them weight (a frame-only pipeline
    /// model fine-tuned with the centre-line input).
    pub fn widen_motion(&mut self, inputs: usize, device: &Device) {
        let [_, hidden] = self.motion_encoder.weight.dims();
        let weight = Tensor::cat(
            vec![
                self.motion_encoder.weight.val(),
                Tensor::zeros([inputs, hidden], device),
            ],
            0,
        );
        // A new leaf of the graph, as a weight read from a file is.
        self.motion_encoder.weight = Param::from_tensor(weight.detach());
    }

    /// Starts the Gaussian's log standard deviation afresh at `value` for every action.
    pub fn reset_log_std(&mut self, value: f64, device: &Device) {
        self.log_std = log_std(self.log_std.dims()[0], value, device);
    }

    pub fn sizes(&self) -> LstmSizes {
        let [lstm, _] = self.lstm_hidden.weight.dims();
        let [motion, hidden] = self.motion_encoder.weight.dims();
        let [_, actions] = self.policy_mean.weight.dims();
        let sensor = match &self.sensor_encoder {
            SensorEncoder::Cnn(c) => SensorShape::Frame {
                width: c.width,
                height: c.height,
            },
            SensorEncoder::Mlp(l) => SensorShape::Vector(l.weight.dims()[0]),
        };
        LstmSizes {
            sensor,
            motion,
            lstm,
            hidden,
            actions,
        }
    }

    /// Sensor rows [N, len] (a frame's pixels row-major) -> rectified features.
    fn features(&self, sensor: Tensor<2>) -> Tensor<2> {
        match &self.sensor_encoder {
            SensorEncoder::Cnn(c) => {
                let n = sensor.dims()[0];
                let mut x = sensor.reshape([n, 1, c.height, c.width]);
                for conv in c.convs() {
                    x = relu(conv.forward(x));
                }
                relu(c.fc.forward(x.flatten(1, 3)))
            }
            SensorEncoder::Mlp(l) => relu(l.forward(sensor)),
        }
    }

    /// sensor [T*N, len] and motion [T*N, M] (normalised, step-major: row t*N + i
    /// is step t of sequence i), `state` the sequences' state before step 0, `starts`
    /// [T*N] true where an episode starts (the state is zeroed before that step) ->
    /// heads over every row and the state after step T-1.
    pub fn forward_sequences(
        &self,
        sensor: Tensor<2>,
        motion: Tensor<2>,
        state: LstmState,
        starts: &[bool],
    ) -> (Heads, LstmState) {
        let n = state.h.dims()[0];
        let rows = starts.len();
        assert_eq!(rows % n, 0, "rows are whole steps of every sequence");
        let device = sensor.device();
        let features = self.features(sensor);
        let gates_x = self.lstm_input.forward(features.clone());
        let l = state.h.dims()[1];
        let LstmState { mut h, mut c } = state;
        let mut outputs = Vec::with_capacity(rows / n);
        for t in 0..rows / n {
            let step_starts = &starts[t * n..(t + 1) * n];
            if step_starts.iter().any(|&s| s) {
                let keep: Vec<f32> = step_starts
                    .iter()
                    .map(|&s| if s { 0.0 } else { 1.0 })
                    .collect();
                let keep = Tensor::<2>::from_data(TensorData::new(keep, [n, 1]), &device);
                h = h * keep.clone();
                c = c * keep;
            }
            let g = gates_x.clone().narrow(0, t * n, n) + self.lstm_hidden.forward(h);
            let i = sigmoid(g.clone().narrow(1, 0, l));
            let o = sigmoid(g.clone().narrow(1, l, l));
            let f = sigmoid(g.clone().narrow(1, 2 * l, l));
            let cell = g.narrow(1, 3 * l, l).tanh();
            c = f * c + i * cell;
            h = o * c.clone().tanh();
            outputs.push(h.clone());
        }
        let lstm_out = Tensor::cat(outputs, 0);
        let m = self.motion_encoder.forward(motion).tanh();
        let shared = relu(
            self.shared
                .forward(Tensor::cat(vec![features, lstm_out, m], 1)),
        );
        let heads = Heads {
            mean: self.policy_mean.forward(shared.clone()),
            value: self.value_out.forward(shared).squeeze_dim(1),
        };
        (heads, LstmState { h, c })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small(sensor: SensorShape, device: &Device) -> LstmNet {
        let sizes = LstmSizes {
            sensor,
            motion: 5,
            lstm: 8,
            hidden: 16,
            actions: 2,
        };
        LstmNet::new(sizes, -0.5, 4, device)
    }

    fn rows_of(n: usize, len: usize, k: usize) -> Vec<f32> {
        (0..n * len)
            .map(|i| ((i * 13 + k * 7) % 29) as f32 / 28.0)
            .collect()
    }

    fn matrix(data: &[f32], cols: usize, d: &Device) -> Tensor<2> {
        Tensor::from_data(TensorData::new(data.to_vec(), [data.len() / cols, cols]), d)
    }

    fn floats<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().unwrap()
    }

    #[test]
    fn a_sequence_equals_its_steps_one_at_a_time_with_resets() {
        // Two sequences of three steps; sequence 1 starts an episode at step 2, so its
        // state is zeroed there. Both sensor encoders.
        let d = Device::flex();
        for shape in [
            SensorShape::Frame {
                width: 36,
                height: 36,
            },
            SensorShape::Vector(5),
        ] {
            let net = small(shape, &d);
            assert_eq!(net.sizes().sensor, shape);
            let (n, t, px) = (2, 3, shape.row_len());
            let sensor = rows_of(n * t, px, 1);
            let motion = rows_of(n * t, 5, 2);
            let starts = [false, false, false, false, false, true];
            let init = || LstmState {
                h: Tensor::full([n, 8], 0.3, &d),
                c: Tensor::full([n, 8], -0.2, &d),
            };
            let (whole, end) = net.forward_sequences(
                matrix(&sensor, px, &d),
                matrix(&motion, 5, &d),
                init(),
                &starts,
            );
            let whole = floats(whole.value);
            let mut state = init();
            let mut stepped = Vec::new();
            for s in 0..t {
                let rows = s * n..(s + 1) * n;
                let (h, next) = net.forward_sequences(
                    matrix(&sensor[rows.start * px..rows.end * px], px, &d),
                    matrix(&motion[rows.start * 5..rows.end * 5], 5, &d),
                    state,
                    &starts[rows],
                );
                stepped.extend(floats(h.value));
                state = next;
            }
            for (a, b) in whole.iter().zip(&stepped) {
                assert!((a - b).abs() < 1e-6, "{shape:?}: {whole:?} vs {stepped:?}");
            }
            assert_eq!(floats(end.h), floats(state.h));
            // The reset matters: without it sequence 1's last value differs.
            let (no_reset, _) = net.forward_sequences(
                matrix(&sensor, px, &d),
                matrix(&motion, 5, &d),
                init(),
                &[false; 6],
            );
            let no_reset = floats(no_reset.value);
            assert!((no_reset[5] - whole[5]).abs() > 1e-6, "{shape:?}");
            assert_eq!(no_reset[4], whole[4]);
        }
    }

    #[test]
    fn frame_sizes_follow_the_convolutions() {
        let frame = |width, height| SensorShape::Frame { width, height };
        assert_eq!(
            frame(84, 84).conv_outputs(),
            Some([(20, 20), (9, 9), (7, 7)])
        );
        assert_eq!(frame(20, 84).conv_outputs(), None);
        assert_eq!(SensorShape::Vector(5).conv_outputs(), None);
    }
}
