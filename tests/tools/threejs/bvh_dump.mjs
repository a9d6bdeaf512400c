// Imports BVH files with three.js BVHLoader (npm `three`) and prints what three.js made of them:
//   node bvh_dump.mjs FILE.bvh FK.json [FILE.bvh FK.json ...]
// Each FK.json is fk_dump's output for the file before it: its sampled frames are the ones
// printed, and its position_axes say which joints carry position channels (for "method" below).
// Prints a JSON list with, per file, {"bones": [names of the non-End-Site bones], "end_sites": count, "frames": N,
// "frame_time": s, "samples": [{"frame": F, "raw": [[x,y,z] per bone], "method": [...]}]}.
// "raw" is three.js as it is: each bone at its track's keyframe F, world positions from the
// bones' matrices. "method" is the same with METHOD.md §1's convention: three.js adds the OFFSET
// to position channel values, METHOD (and Blender) let them replace it, so on axes that have a
// position channel the OFFSET is subtracted back from the keyframe before posing.
import { readFileSync } from 'node:fs';
import { Vector3 } from 'three';
import { BVHLoader } from 'three/addons/loaders/BVHLoader.js';

function dump(file, fkFile) {
  const fk = JSON.parse(readFileSync(fkFile, 'utf8'));
  const result = new BVHLoader().parse(readFileSync(file, 'utf8'));
  const bones = result.skeleton.bones;
  const joints = bones.filter((b) => b.name !== 'ENDSITE');
  const tracks = new Map(result.clip.tracks.map((t) => [t.name, t]));
  const rest = new Map(bones.map((b) => [b, b.position.clone()]));
  const frames = tracks.get(joints[0].name + '.position').times.length;
  const frameTime = frames > 1 ? tracks.get(joints[0].name + '.position').times[1] : 0;

  function pose(frame, method) {
    joints.forEach((bone, j) => {
      const p = tracks.get(bone.name + '.position');
      const q = tracks.get(bone.name + '.quaternion');
      bone.position.fromArray(p.values, frame * 3);
      if (method) {
        const axes = fk.position_axes[j];
        const offset = rest.get(bone);
        if (axes[0]) bone.position.x -= offset.x;
        if (axes[1]) bone.position.y -= offset.y;
        if (axes[2]) bone.position.z -= offset.z;
      }
      bone.quaternion.fromArray(q.values, frame * 4);
    });
    bones[0].updateMatrixWorld(true);
    return joints.map((b) => b.getWorldPosition(new Vector3()).toArray());
  }

  const samples = fk.samples.map((s) => ({ frame: s.frame, raw: pose(s.frame, false),
                                           method: pose(s.frame, true) }));
  return {
    bones: joints.map((b) => b.name),
    end_sites: bones.length - joints.length,
    frames,
    frame_time: frameTime,
    samples,
  };
}

const args = process.argv.slice(2);
if (args.length < 2 || args.length % 2) {
  console.error('usage: node bvh_dump.mjs FILE.bvh FK.json [FILE.bvh FK.json ...]');
  process.exit(2);
}
const out = [];
for (let i = 0; i < args.length; i += 2) out.push(dump(args[i], args[i + 1]));
process.stdout.write(JSON.stringify(out) + '\n');
