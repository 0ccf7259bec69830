// DarkSLAM web viewer: draws the state darkslam serves (/state.json, and /events while a run
// goes; the schema is src/view/state_json.h) with three.js r111 (the global THREE). Once drawn,
// window.darkslamViewer and <pre id="viewer-summary"> say what was drawn, for tests and scripts.
(function () {
  'use strict';
  const STATES = ['NOT_INITIALIZED', 'OK', 'LOST', 'ROTATION_ONLY'];  // io::TrackingState order
  const STATE_COLOURS = ['#ffc04d', '#5fd35f', '#ff5c5c', '#c080ff'];
  const $ = (id) => document.getElementById(id);

  const summary = { ready: false, mode: null, points: 0, keyframes: 0, poses: 0, gt: 0, frame: null,
                    frames: 0, state: null, updates: 0, edges: { covisibility: 0, spanning: 0, loop: 0 },
                    keypoints: 0, inliers: 0, images: { raw: 0, enhanced: 0 } };
  window.darkslamViewer = summary;

  // --- the 3-D scene --------------------------------------------------------------------
  const canvas = $('three');
  const renderer = new THREE.WebGLRenderer({ canvas: canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(0x111418);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(50, 1, 0.01, 1000);
  camera.up.set(0, -1, 0);  // the run's world is its first camera's frame: y points down
  const controls = new THREE.OrbitControls(camera, canvas);
  controls.addEventListener('change', render);
  let userMoved = false;  // the view follows the content until the user moves it
  controls.addEventListener('start', () => { userMoved = true; });
  let last = null;     // the last state drawn

  const groups = {};
  function group(name) {
    if (groups[name]) scene.remove(groups[name]);
    groups[name] = new THREE.Group();
    scene.add(groups[name]);
    return groups[name];
  }

  function resize() {
    const w = canvas.clientWidth || 800, h = canvas.clientHeight || 600;
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    render();
  }
  function render() { renderer.render(scene, camera); }
  window.addEventListener('resize', resize);

  function geometry(xyz, colours) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(xyz, 3));
    if (colours) g.setAttribute('color', new THREE.Float32BufferAttribute(colours, 3));
    return g;
  }
  function segments(xyz, colour, opacity) {
    return new THREE.LineSegments(geometry(xyz), new THREE.LineBasicMaterial(
      { color: colour, transparent: opacity < 1, opacity: opacity }));
  }

  // Blue (low) to red (high) through green and yellow.
  function ramp(t) {
    t = Math.min(1, Math.max(0, t));
    return new THREE.Color().setHSL((1 - t) * 0.66, 0.9, 0.55);
  }
  function quantile(values, q) {
    const v = values.filter(Number.isFinite).sort((a, b) => a - b);
    return v.length ? v[Math.min(v.length - 1, Math.floor(q * v.length))] : 0;
  }

  function drawPoints(points) {
    const g = group('points');
    const xyz = (points && points.xyz) || [];
    const n = xyz.length / 3;
    if (!n) return 0;
    const byObs = $('point-colour').value === 'obs';
    const value = new Array(n);
    for (let i = 0; i < n; ++i) value[i] = byObs ? points.obs[i] : -xyz[3 * i + 1];  // height: -y
    const lo = quantile(value, 0.05), hi = quantile(value, 0.95);
    const colours = new Float32Array(3 * n);
    for (let i = 0; i < n; ++i) {
      const c = ramp(hi > lo ? (value[i] - lo) / (hi - lo) : 0.5);
      colours.set([c.r, c.g, c.b], 3 * i);
    }
    g.add(new THREE.Points(geometry(xyz, colours), new THREE.PointsMaterial(
      { size: 2, sizeAttenuation: false, vertexColors: THREE.VertexColors })));
    $('legend').textContent = byObs ? `points: ${lo}..${hi} observations (blue..red)`
                                    : `points: height ${lo.toFixed(2)}..${hi.toFixed(2)} (blue..red)`;
    return n;
  }

  // A camera frustum of `size` at pose [tx,ty,tz,qx,qy,qz,qw] (T_w_c), as line segments.
  const FRUSTUM = [[0, 0, 0], [-1, -0.75, 1.5], [1, -0.75, 1.5], [1, 0.75, 1.5], [-1, 0.75, 1.5]];
  const FRUSTUM_EDGES = [[0, 1], [0, 2], [0, 3], [0, 4], [1, 2], [2, 3], [3, 4], [4, 1]];
  function frustum(out, pose, size) {
    const m = new THREE.Matrix4().compose(new THREE.Vector3(pose[0], pose[1], pose[2]),
      new THREE.Quaternion(pose[3], pose[4], pose[5], pose[6]), new THREE.Vector3(size, size, size));
    const c = FRUSTUM.map((p) => new THREE.Vector3(p[0], p[1], p[2]).applyMatrix4(m));
    for (const [a, b] of FRUSTUM_EDGES) out.push(c[a].x, c[a].y, c[a].z, c[b].x, c[b].y, c[b].z);
  }

  function drawKeyframes(kfs, size) {
    const g = group('keyframes');
    const pose = (kfs && kfs.pose) || [];
    const n = pose.length / 7;
    if (!n || !$('show-keyframes').checked) return n;
    const xyz = [];
    for (let i = 0; i < n; ++i) frustum(xyz, pose.slice(7 * i, 7 * i + 7), size);
    g.add(segments(xyz, 0x4da6ff, 0.9));
    return n;
  }

  function drawEdges(edges) {
    const g = group('edges');
    const count = { covisibility: 0, spanning: 0, loop: 0 };
    if (!edges) return count;
    const style = { covisibility: [0x3d8f5a, 0.35], spanning: [0xd0d060, 0.8], loop: [0xff40ff, 1] };
    for (const kind of ['covisibility', 'spanning', 'loop']) {
      const xyz = edges[kind] || [];
      count[kind] = xyz.length / 6;
      const box = $('show-' + kind);
      if (xyz.length && (!box || box.checked)) g.add(segments(xyz, style[kind][0], style[kind][1]));
    }
    return count;
  }

  // The trajectory, coloured by each pose's error (finished runs with ground truth) or plain.
  function drawTrajectory(traj, gt) {
    const g = group('trajectory');
    const xyz = (traj && traj.xyz) || [];
    const n = xyz.length / 3;
    if (n >= 2) {
      let colours = null;
      if (traj.error_m) {
        const hi = Math.max(quantile(traj.error_m.filter((e) => e !== null), 0.95), 1e-6);
        colours = new Float32Array(3 * n);
        for (let i = 0; i < n; ++i) {
          const e = traj.error_m[i];
          const c = e === null ? new THREE.Color(0x808080) : ramp(e / hi);
          colours.set([c.r, c.g, c.b], 3 * i);
        }
        const legend = $('legend');
        legend.textContent += `${legend.textContent ? ' | ' : ''}path: error 0..${hi.toFixed(3)} m against the ` +
          'aligned ground truth (dashed; blue..red, grey: unmatched)';
      }
      g.add(new THREE.Line(geometry(xyz, colours), new THREE.LineBasicMaterial(
        colours ? { vertexColors: THREE.VertexColors } : { color: 0xffffff })));
    }
    const ngt = gt && gt.xyz ? gt.xyz.length / 3 : 0;
    if (ngt >= 2 && $('show-gt').checked) {
      g.add(new THREE.Line(geometry(gt.xyz), new THREE.LineDashedMaterial(
        { color: 0xaaaaaa, dashSize: 0.02, gapSize: 0.02 })).computeLineDistances());
    }
    return { poses: n, gt: ngt };
  }

  function drawCurrentPose(frame, size) {
    const g = group('current');
    if (!frame || !frame.pose) return;
    const xyz = [];
    frustum(xyz, frame.pose, size * 1.6);
    g.add(segments(xyz, 0xff3030, 1));
  }

  // Fits the view to what is drawn (until the user moves it: then the user's view is kept).
  function fitView(box) {
    if (userMoved || box.isEmpty()) return;
    const c = box.getCenter(new THREE.Vector3());
    const r = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 0.05);
    camera.position.set(c.x, c.y - r * 0.8, c.z - r * 1.8);
    camera.near = r / 100;
    camera.far = r * 100;
    camera.updateProjectionMatrix();
    controls.target.copy(c);
    controls.update();
  }

  function sceneSize(s) {
    const box = new THREE.Box3();
    const add = (xyz) => { for (let i = 0; xyz && i + 2 < xyz.length; i += 3) box.expandByPoint(new THREE.Vector3(xyz[i], xyz[i + 1], xyz[i + 2])); };
    add(s.trajectory && s.trajectory.xyz);
    if (s.keyframes && s.keyframes.pose) for (let i = 0; i < s.keyframes.pose.length; i += 7) add(s.keyframes.pose.slice(i, i + 3));
    if (box.isEmpty()) add(s.points && s.points.xyz);
    return box;
  }

  // --- the 2-D panels ---------------------------------------------------------------------
  function statusPanel(s) {
    const f = s.frame || {};
    const rows = [['frame', f.index !== undefined ? `${f.index} (${s.frames} so far)` : '-'],
      ['state', f.state ? `<b class="state-${f.state}">${f.state}</b>` : '-'], ['map', f.map_id !== undefined ? f.map_id : '-'],
      ['map points / keyframes', `${summary.points} / ${summary.keyframes}`], ['loop edges', s.loops || 0]];
    if (f.light) rows.push(['light: exposure, noise (DN), gain', `${f.light.exposure_dn.toFixed(1)}, ${f.light.noise_dn.toFixed(2)}, ${f.light.gain.toFixed(2)}`]);
    if (f.timing_ms) rows.push(['ms: enhance, extract, track', `${f.timing_ms.enhance.toFixed(1)}, ${f.timing_ms.extract.toFixed(1)}, ${f.timing_ms.track.toFixed(1)}`]);
    if (f.keypoints) rows.push(['keypoints / tracked inliers', `${f.keypoints.length / 2} / ${f.inliers.length}`]);
    if (s.eval) rows.push(['ATE RMSE (Sim(3)), CR', `${s.eval.ate_rmse_m.toFixed(4)} m, ${s.eval.cr.toFixed(3)}`]);
    if (s.summary && s.summary.enhancer) rows.push(['enhancer', s.summary.enhancer]);
    if (s.run) rows.push(['run', s.run]);
    $('status').innerHTML = rows.map(([k, v]) => `<div><span>${k}</span><b>${v}</b></div>`).join('');
  }

  function keypointOverlay(id, f) {
    const c = $(id);
    c.width = f.width;
    c.height = f.height;
    const ctx = c.getContext('2d');
    ctx.clearRect(0, 0, c.width, c.height);
    const inlier = new Set(f.inliers);
    for (let i = 0; i < f.keypoints.length / 2; ++i) {
      ctx.fillStyle = inlier.has(i) ? '#4dff4d' : '#ff9f40';
      ctx.fillRect(f.keypoints[2 * i] - 1.5, f.keypoints[2 * i + 1] - 1.5, 3, 3);
    }
  }

  function framePanels(s) {
    const f = s.frame;
    const live = f && f.width;
    document.querySelector('.frames').classList.toggle('none', !live);
    if (!live) return;
    const v = summary.updates;
    $('raw').src = `/frame/raw.jpg?v=${v}`;
    $('enhanced').src = `/frame/enhanced.jpg?v=${v}`;
    keypointOverlay('enhanced-kp', f);
  }

  // Series over frames as lines in a small canvas: on one scale (its top value at the right), or
  // each on its own (`own`: the labels then carry each series' top value).
  function plot(id, series, colours, labels, own) {
    const c = $(id), ctx = c.getContext('2d');
    ctx.clearRect(0, 0, c.width, c.height);
    const n = Math.max(0, ...series.map((s) => s.length));
    if (n < 2) return;
    const top = (s) => Math.max(1e-6, quantile(s, 0.98)) * 1.1;
    const shared = Math.max(...series.map(top));
    let x = 4;
    series.forEach((s, k) => {
      const hi = own ? top(s) : shared;
      ctx.strokeStyle = colours[k];
      ctx.beginPath();
      s.forEach((y, i) => { const px = (i / (n - 1)) * c.width, py = c.height - (Math.min(y, hi) / hi) * (c.height - 12); i ? ctx.lineTo(px, py) : ctx.moveTo(px, py); });
      ctx.stroke();
      ctx.fillStyle = colours[k];
      const label = own ? `${labels[k]} (${hi.toFixed(hi < 10 ? 2 : 1)})` : labels[k];
      ctx.fillText(label, x, 10);
      x += ctx.measureText(label).width + 10;
    });
    if (!own) {
      ctx.fillStyle = '#8fa3b8';
      ctx.fillText(shared.toFixed(1), c.width - 30, 10);
    }
  }

  function statePlot(states) {
    const c = $('state-plot'), ctx = c.getContext('2d');
    ctx.clearRect(0, 0, c.width, c.height);
    const n = states ? states.length : 0;
    for (let i = 0; i < n; ++i) {
      ctx.fillStyle = STATE_COLOURS[states[i]] || '#888';
      ctx.fillRect(Math.floor((i / n) * c.width), 0, Math.ceil(c.width / n), c.height);
    }
  }

  function seriesPanels(s) {
    const se = s.series || {};
    const light = se.light || se;  // finished runs: diagnostics.txt; live: the last frames
    if (light.exposure_dn) plot('light-plot', [light.exposure_dn, light.noise_dn, light.gain],
      ['#ffd24d', '#ff7f7f', '#7fbfff'], ['exposure DN', 'noise DN', 'gain'], true);
    if (se.track_ms) {
      plot('timing-plot', [se.enhance_ms, se.extract_ms, se.track_ms], ['#ffd24d', '#7fbfff', '#5fd35f'], ['enhance', 'extract', 'track']);
    } else if (s.summary && s.summary.timing_ms) {  // finished: the run's medians
      const t = s.summary.timing_ms, c = $('timing-plot'), ctx = c.getContext('2d');
      ctx.clearRect(0, 0, c.width, c.height);
      ['enhance', 'extract', 'track', 'total'].forEach((k, i) => {
        const v = t[k] ? t[k].median : 0, hi = t.total ? t.total.median * 1.1 : 1;
        ctx.fillStyle = ['#ffd24d', '#7fbfff', '#5fd35f', '#d8dde3'][i];
        ctx.fillRect(60, 8 + i * 25, (c.width - 150) * v / hi, 16);
        ctx.fillText(k, 4, 20 + i * 25);
        ctx.fillText(`${v.toFixed(2)} (median)`, c.width - 80, 20 + i * 25);
      });
    }
    statePlot(se.state);
  }

  // --- drawing a state --------------------------------------------------------------------
  function draw(s) {
    last = s;
    summary.updates += 1;
    summary.mode = s.mode;
    $('mode').textContent = s.mode === 'live' ? 'live run' : 'finished run';
    const box = sceneSize(s);
    const size = Math.max(box.isEmpty() ? 0.05 : box.getSize(new THREE.Vector3()).length() / 60, 0.005);
    $('legend').textContent = '';
    summary.points = drawPoints(s.points);
    summary.keyframes = drawKeyframes(s.keyframes, size);
    summary.edges = drawEdges(s.edges);
    const t = drawTrajectory(s.trajectory, s.gt);
    summary.poses = t.poses;
    summary.gt = t.gt;
    drawCurrentPose(s.frame, size);
    summary.frames = s.frames || 0;
    summary.frame = s.frame ? s.frame.index : null;
    summary.state = s.frame ? s.frame.state : null;
    summary.keypoints = s.frame && s.frame.keypoints ? s.frame.keypoints.length / 2 : 0;
    summary.inliers = s.frame && s.frame.inliers ? s.frame.inliers.length : 0;
    statusPanel(s);
    framePanels(s);
    seriesPanels(s);
    fitView(box);
    resize();
    summary.ready = true;
    $('viewer-summary').textContent = JSON.stringify(summary);
  }

  // The frame images' widths once loaded (0: none yet), for the summary.
  for (const id of ['raw', 'enhanced']) {
    $(id).addEventListener('load', () => {
      summary.images[id] = $(id).naturalWidth;
      $('viewer-summary').textContent = JSON.stringify(summary);
    });
  }

  for (const id of ['point-colour', 'show-covisibility', 'show-spanning', 'show-keyframes', 'show-gt']) {
    $(id).addEventListener('change', () => { if (last) { summary.updates -= 1; draw(last); } });
  }

  function showError(text) {
    $('status').textContent = text;
    summary.error = text;
    $('viewer-summary').textContent = JSON.stringify(summary);
  }

  fetch('/state.json').then((r) => r.json()).then((s) => {
    draw(s);
    if (s.mode !== 'live') return;
    // ?updates=N: stop following after N streamed updates, so that a headless browser (which
    // waits while a request is open) can take its picture of a live run.
    const stopAfter = Number(new URLSearchParams(window.location.search).get('updates')) || 0;
    const events = new EventSource('/events');
    let streamed = 0;
    events.addEventListener('state', (e) => {
      draw(JSON.parse(e.data));
      summary.streamed = ++streamed;
      $('viewer-summary').textContent = JSON.stringify(summary);
      if (stopAfter && streamed >= stopAfter) events.close();
    });
    events.onerror = () => { $('mode').textContent = 'live run (disconnected: the run has ended?)'; };
  }).catch((e) => showError('cannot load the state: ' + e));
})();
