#!/usr/bin/env python3
"""Select and extract public point-cloud test files from fetched mirrors."""
import fnmatch, hashlib, json, os, re, subprocess, sys
MIR = '/work/.mirror'
OUT = '/work/conformance/files'
MAXSZ = 4 * 1024 * 1024
EXT = re.compile(r'\.(las|laz|ply|pcd|e57|ptx|pts|xyz)$', re.I)
# brief order = dedupe priority
REPOS = ['PDAL/PDAL', 'laspy/laspy', 'hobuinc/laz-perf', 'laz-rs/laz-rs', 'gadomski/las-rs',
         'libLAS/libLAS', 'LASzip/LASzip', 'r-lidar/lidR', 'asmaloney/libE57Format',
         'asmaloney/libE57Format-test-data', 'cry-inc/e57', 'davidcaron/pye57',
         'PointCloudLibrary/pcl', 'PointCloudLibrary/data', 'visgl/loaders.gl', 'jerry73204/pcd-rs',
         'Fluci/ply-rs', 'dranjan/python-plyfile', 'daavoo/pyntcloud', 'isl-org/Open3D',
         'CloudCompare/CloudCompare']
# per repo: (include globs, exclude globs, extra text files explicitly chosen)
RULES = {
 'PDAL/PDAL': (['test/data/*'],
   ['test/data/ept/lone-star-invalid-tile/*', 'test/data/ept/source/*',
    'test/data/ept/lone-star-laszip/ept-data/[1-9]*', 'test/data/ept/bad-pointcount/*',
    'test/data/las/sample_nc.las', 'test/data/autzen/thin-2.las', 'test/data/autzen/autzen-thin-srs.las'],
   ['test/data/text/badheader.txt', 'test/data/text/crlf_test.txt', 'test/data/text/crlf_test2.txt',
    'test/data/text/decimate_file_grid.txt', 'test/data/text/file1.txt', 'test/data/text/largescan.txt',
    'test/data/text/missingheader.txt', 'test/data/text/numeric_dim.txt', 'test/data/text/quoted.txt',
    'test/data/text/quoted2.txt', 'test/data/text/utm17_1.txt', 'test/data/text/utm17_2.txt',
    'test/data/text/utm17_3.txt', 'test/data/text/with_edgeofflightline.txt',
    'test/data/text/duplicates-sorted.txt', 'test/data/autzen/autzen-point-format-3.txt',
    'test/data/filters/radiusassign/grid_20x10x10.txt', 'test/data/filters/hextest.txt',
    'test/data/filters/hagtest.txt', 'test/data/filters/delaunaytest.txt']),
 'PointCloudLibrary/pcl': (['test/*'],
   ['test/2d/*', 'test/grabber_sequences/pcd/frame_20121214T142256*', 'test/brisk_*',
    'test/bun01.pcd', 'test/bun02.pcd', 'test/bun03.pcd', 'test/stereo_right.pcd', 'test/office1.pcd',
    'test/milk_cartoon_all_small_clorox.pcd', 'test/five_people.pcd', 'test/ism_t*', 'test/office2_keypoints.pcd'],
   ['test/2d/lena.pcd']),
 'PointCloudLibrary/data': ([
    'terrain/samp11-utm.pcd', 'terrain/samp11-utm-ground.pcd', 'terrain/FSite8_red2-utm.pcd',
    'tutorials/ism_train_cat.pcd', 'tutorials/pairwise/capture0001.pcd', 'tutorials/room_scan1.pcd',
    'tutorials/region_growing_tutorial.pcd', 'tutorials/template_alignment/object_template_0.pcd',
    'tutorials/template_alignment/person.pcd', 'tutorials/min_cut_segmentation_tutorial.pcd',
    'biwi_face_database/model.pcd', 'segmentation/mOSD/learn/learn0.pcd'], [], []),
 'visgl/loaders.gl': (['cpp/Model3DTiler/test/resources/*', 'modules/*/test/data/*'], ['modules/ply/test/data/bun_zipper.ply'],
    ['cpp/Model3DTiler/test/resources/ripple.txt']),
 'daavoo/pyntcloud': (['tests/data/*'], [], []),
}
DEFAULT = (['*'], [], [])

def git(d, *a, binary=False):
    return subprocess.run(['git', '-C', d] + list(a), check=True, capture_output=True, text=not binary).stdout

def m(p, globs):
    return any(fnmatch.fnmatchcase(p, g) for g in globs)

manifest, skipped, seen = [], [], {}
for repo in REPOS:
    d = os.path.join(MIR, repo.replace('/', '+'), 'repo')
    if not os.path.isdir(d):
        skipped.append({'repo': repo, 'why': 'not fetched'}); continue
    commit = git(d, 'rev-parse', 'HEAD').strip()
    inc, exc, extra = RULES.get(repo, DEFAULT)
    for line in git(d, 'ls-tree', '-r', '-l', 'HEAD').splitlines():
        meta, path = line.split('\t', 1)
        mode, typ, obj, size = meta.split()
        if typ != 'blob':
            continue
        if not ((EXT.search(path) and m(path, inc) and not m(path, exc)) or path in extra):
            continue
        if size == 'BAD' or size == '-':
            skipped.append({'repo': repo, 'path': path, 'why': 'blob absent from snapshot (>=4 MiB or LFS)'}); continue
        size = int(size)
        if size > MAXSZ:
            skipped.append({'repo': repo, 'path': path, 'why': f'size {size} > 4 MiB'}); continue
        data = git(d, 'cat-file', 'blob', obj, binary=True)
        if data.startswith(b'version https://git-lfs'):
            skipped.append({'repo': repo, 'path': path, 'why': 'Git LFS pointer'}); continue
        if obj in seen:
            skipped.append({'repo': repo, 'path': path, 'why': 'identical content to ' + seen[obj]}); continue
        rel = repo.replace('/', '+') + '/' + path
        seen[obj] = rel
        dst = os.path.join(OUT, rel)
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        with open(dst, 'wb') as f:
            f.write(data)
        manifest.append({'file': rel, 'repo': repo, 'commit': commit, 'path': path, 'size': len(data),
                         'sha256': hashlib.sha256(data).hexdigest()})
json.dump(manifest, open('/work/conformance/manifest.json', 'w'), indent=1)
json.dump(skipped, open('/work/conformance/skipped.json', 'w'), indent=1)
print(len(manifest), 'files', sum(x['size'] for x in manifest) / 2**20, 'MiB;', len(skipped), 'skipped')
