"""An independent reader (laspy) on the labels LAS/LAZ tankseg writes: the classification is 64 +
label (noise: ASPRS class 7), the point source ID the instance, the RGB the class colour (16-bit),
point for point with the contract's labels PLY of the same run (its float coordinates to 0.2 mm),
and the extra-bytes attribute `deviation` equal to the PLY's `float deviation` (NaN where NaN).
    python3 tests/las_check.py labels.ply labels.las [labels.laz ...]
Prints one line per file and exits 1 on the first disagreement."""
import sys
import numpy as np
import laspy

# The class colours of the contract's classes (crate/tankseg-core/src/class.rs), by label code.
COLOURS = {0: 0x8c8c8c, 1: 0x3b6fd6, 2: 0x2fb3c9, 3: 0xe0a21b, 4: 0x8e5bd0, 5: 0x40b04a, 6: 0x9bd14a,
           7: 0xe8682c, 8: 0xe23b5a, 9: 0xf2e14c, 10: 0xb9a48a, 255: 0x4a4a55}


def read_labels_ply(path):
    data = open(path, 'rb').read()
    end = data.index(b'end_header\n') + len(b'end_header\n')
    header = data[:end].decode('ascii')
    count = int(next(l.split()[2] for l in header.splitlines() if l.startswith('element vertex')))
    types = {'float': '<f4', 'uchar': 'u1', 'ushort': '<u2'}
    rec = np.dtype([(l.split()[2], types[l.split()[1]]) for l in header.splitlines() if l.startswith('property')])
    v = np.frombuffer(data, dtype=rec, count=count, offset=end)
    xyz = np.stack([v['x'], v['y'], v['z']], axis=1).astype(np.float64)
    deviation = v['deviation'] if 'deviation' in rec.names else None
    return xyz, v['label'], v['instance'], deviation


def main():
    xyz, label, instance, deviation = read_labels_ply(sys.argv[1])
    expected_class = np.where(label == 255, 7, 64 + label.astype(np.int32))
    table = np.zeros((256, 3), dtype=np.int64)
    for code, c in COLOURS.items():
        table[code] = [(c >> 16) & 255, (c >> 8) & 255, c & 255]
    for path in sys.argv[2:]:
        las = laspy.read(path)
        problems = []
        if len(las.points) != len(label):
            problems.append(f'{len(las.points)} points, the PLY has {len(label)}')
        else:
            if not np.array_equal(np.asarray(las.classification), expected_class):
                problems.append('classification is not 64 + label (7 for noise)')
            if not np.array_equal(np.asarray(las.point_source_id), instance):
                problems.append('point source ID is not the instance')
            colour = np.stack([np.asarray(las.red), np.asarray(las.green), np.asarray(las.blue)], axis=1) // 257
            if not np.array_equal(colour, table[label]):
                problems.append('RGB is not the class colour')
            finite = np.isfinite(xyz).all(axis=1)
            got = np.stack([np.asarray(las.x), np.asarray(las.y), np.asarray(las.z)], axis=1)
            worst = np.abs(got[finite] - xyz[finite]).max()
            if worst > 2e-4:
                problems.append(f'coordinates off by {worst:.6f} m')
            if deviation is not None:
                if 'deviation' not in las.point_format.extra_dimension_names:
                    problems.append('no extra-bytes deviation')
                elif not np.array_equal(np.asarray(las['deviation']), deviation, equal_nan=True):
                    problems.append('deviation is not the PLY\'s')
        print(f'{path}: {"; ".join(problems) if problems else "ok"} ({len(las.points)} points, LAS {las.header.version}, format {las.header.point_format.id})')
        if problems:
            sys.exit(1)


main()
