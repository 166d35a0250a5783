// The "use my camera" switch: estimates the six weights from the user's
// face in the browser and hands them to onWeights (the page publishes them
// as if the sliders had moved). The camera picture never leaves the page:
// face-api (vendor/face-api/, with the TensorFlow.js it bundles; loaded
// only when the switch is first turned on) finds the face box (its tiny
// face detector) and classifies the expression in it (its expression net,
// 7 classes). Mapping of the classes to omote's weights (EXPRESSIONS in
// publish.js):
//   angry -> anger, disgusted -> disgust, fearful -> fear, happy ->
//   happiness, sad -> sadness, surprised -> surprise; neutral -> none (its
//   probability is what takes the others down to 0).
//   weight = max(0, (p - FLOOR) / (1 - FLOOR)) for the class's probability
//   p, FLOOR = 0.15: the net spreads a few percent over every class even
//   on a still face, and that must not twitch the avatar.
// The weights are smoothed exponentially (time constant TAU_S; they move
// 1 - exp(-dt / TAU_S) of the way to the latest estimate every STEP_MS,
// smoothWeights) and ease back to neutral when no face is found for
// LOST_MS. They start from the weights the avatar shows when the switch is
// turned on (opts.current: the sliders'), so the face does not jump, and
// every step whose weights differ at the published 3 decimals is sent, the
// last one (onto the target, within SNAP) too.
export const CLASSES = ['angry', 'disgusted', 'fearful', 'happy', 'sad', 'surprised'];
export const FLOOR = 0.15, TAU_S = 0.25, STEP_MS = 50, LOST_MS = 1000, PAUSE_MS = 60, SNAP = 0.002;

// One step of dt seconds from `weights` towards `target`: each weight
// moves 1 - exp(-dt / TAU_S) of the way (never past it), onto it once
// within SNAP.
export function smoothWeights(weights, target, dt) {
  const a = 1 - Math.exp(-Math.max(0, dt) / TAU_S);
  return weights.map((w, k) => {
    const v = w + (target[k] - w) * a;
    return Math.abs(v - target[k]) < SNAP ? target[k] : v;
  });
}
const published = (w) => w.map((v) => Math.round(v * 1000) / 1000);

export function classesToWeights(probs) {
  return CLASSES.map((c) => Math.max(0, ((probs[c] || 0) - FLOOR) / (1 - FLOOR)));
}

function softwareGL() {
  try {
    const gl = document.createElement('canvas').getContext('webgl');
    const ext = gl && gl.getExtension('WEBGL_debug_renderer_info');
    return !gl || /swiftshader|llvmpipe|software/i.test(ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : '');
  } catch { return true; }
}

const MODELS = new URL('../vendor/face-api/', import.meta.url).href;
let faceapi = null;
async function loadModels() {
  if (faceapi) return faceapi;
  const f = await import('../vendor/face-api/face-api.esm.js');
  // WebGL on a GPU; the CPU backend where WebGL is software (SwiftShader,
  // llvmpipe: there the first WebGL runs take tens of seconds and block the
  // page)
  if (!softwareGL()) try { await f.tf.setBackend('webgl'); await f.tf.ready(); } catch { /* below */ }
  if (f.tf.getBackend() !== 'webgl') { await f.tf.setBackend('cpu'); await f.tf.ready(); }
  await f.nets.tinyFaceDetector.loadFromUri(MODELS);
  await f.nets.faceExpressionNet.loadFromUri(MODELS);
  faceapi = f;
  return f;
}

// Builds the switch, the preview and the indicator in `box`.
// onWeights(weights) while on; current() the weights shown when it is
// turned on (the smoothing starts from them). Returns { state, stop(),
// setEnabled(bool) }; state: off | starting | on | error, weights, probs,
// face (a face in the last frame), estimates (frames classified), steps
// (weights sent), ticks (smoothing steps taken) and dt (the last one's, s).
export function cameraSwitch(box, { onWeights, onState = () => {}, current = () => [0, 0, 0, 0, 0, 0] }) {
  box.innerHTML = '<label class="camera-switch"><input type="checkbox" id="camera"> use my camera</label>' +
    '<span id="camera-on" class="camera-on" hidden>● camera on</span>' +
    '<div id="camera-note" class="note" aria-live="polite">the picture stays in this browser: only the six weights are sent</div>' +
    '<video id="camera-preview" muted playsinline hidden aria-label="camera preview"></video>';
  const input = box.querySelector('#camera'), lamp = box.querySelector('#camera-on'),
    noteEl = box.querySelector('#camera-note'), video = box.querySelector('#camera-preview');
  const st = { state: 'off', weights: [0, 0, 0, 0, 0, 0], target: [0, 0, 0, 0, 0, 0], probs: null, face: false, estimates: 0, steps: 0, ticks: 0, dt: 0 };
  let stream = null, stepTimer = 0, running = false, lastFace = 0, lastStep = 0, sent = null;
  const set = (s, text) => {
    st.state = s;
    lamp.hidden = s !== 'on';
    video.hidden = s !== 'on' && s !== 'starting';
    box.classList.toggle('camera-live', s === 'on');
    if (text !== undefined) noteEl.textContent = text;
    onState(s);
  };
  async function detectLoop(f) {
    const opts = new f.TinyFaceDetectorOptions({ inputSize: 160, scoreThreshold: 0.3 });
    while (running) {
      if (video.readyState >= 2) {
        let d = null;
        const t = performance.now();
        try { d = await f.detectSingleFace(video, opts).withFaceExpressions(); } catch { /* a frame it cannot read */ }
        st.lastMs = performance.now() - t;
        if (!running) break;
        st.estimates++;
        st.face = !!d;
        if (d) {
          lastFace = performance.now();
          st.probs = { ...d.expressions };
          st.target = classesToWeights(st.probs);
        } else if (performance.now() - lastFace > LOST_MS) {
          st.target = [0, 0, 0, 0, 0, 0];
        }
      }
      // let the page draw and publish: at most half the time goes to the model
      await new Promise((r) => setTimeout(r, Math.max(PAUSE_MS, st.lastMs || 0)));
    }
  }
  function step() {
    const now = performance.now(), dt = lastStep ? (now - lastStep) / 1000 : STEP_MS / 1000;
    lastStep = now;
    st.ticks++;
    st.dt = dt;
    st.weights = smoothWeights(st.weights, st.target, dt);
    const w = published(st.weights);
    if (w.some((v, k) => v !== sent[k])) {
      sent = w;
      st.steps++;
      onWeights(w);
    }
  }
  async function start() {
    set('starting', 'starting the camera…');
    try {
      if (!navigator.mediaDevices || !navigator.mediaDevices.getUserMedia) throw new Error('this browser gives no camera here (https or localhost needed)');
      stream = await navigator.mediaDevices.getUserMedia({ video: { width: 320, height: 240 }, audio: false });
      video.srcObject = stream;
      await video.play();
      noteEl.textContent = 'loading the face model…';
      const f = await loadModels();
      if (!input.checked) { stop(); return; }
      running = true;
      lastStep = 0;
      // from the face shown now, held there until the first estimate
      st.weights = current().slice();
      st.target = st.weights.slice();
      sent = published(st.weights);
      stepTimer = setInterval(step, STEP_MS);
      set('on', 'the picture stays in this browser: only the six weights are sent');
      detectLoop(f);
    } catch (e) {
      stop();
      input.checked = false;
      set('error', `camera: ${e.message || e.name || e}`);
    }
  }
  function stop() {
    running = false;
    clearInterval(stepTimer);
    if (stream) for (const t of stream.getTracks()) t.stop();
    stream = null;
    video.srcObject = null;
    st.face = false;
    if (st.state !== 'error') set('off', 'the picture stays in this browser: only the six weights are sent');
  }
  input.addEventListener('change', () => { if (input.checked) start(); else stop(); });
  st.backend = () => faceapi && faceapi.tf.getBackend();
  return {
    state: st,
    stop: () => { input.checked = false; stop(); },
    setEnabled(on) {
      input.disabled = !on;
      if (!on && input.checked) { input.checked = false; stop(); }
    },
  };
}
