"""Robustness sweep: random tank layouts (deck widths, the walls the decks run along and their
heights on each, ring depths, stiffeners, face plates), densities, noise, outliers, drift, waviness,
top-deck coverage and unscanned hull patches, generated and segmented by the release binary, each
checked against its truth (7/7 hull within 2 degrees, exact counts, spacing errors). Part of
`npm run test:full`, not of `npm test` (minutes per dozen cases):
    cargo build --release && python3 tests/sweep.py SEED CASES [--big]
--big also draws 10 M and 30 M points. The binary is $TANKSEG_CLI, else target/release/tankseg.
Failing cases are appended to /tmp/bad_cases.txt as `tankseg generate` arguments. A case is
DOUBTED, not failed, where its only fault is a member the truth does not have that the report
doubts (confidence below 0.5): the report said so. tests/sweep_known.txt lists the failures the
pipeline is known to make, with why; they print KNOWN, and FIXED once they pass. The exit status is
1 when any other case failed: a new failure is a regression."""
import json, os, subprocess, random, sys, tempfile
T=os.environ.get('TANKSEG_CLI') or os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'target', 'release', 'tankseg')
work=tempfile.mkdtemp(prefix='tankseg-sweep-')
SCAN,TRUTH,REPORT=(os.path.join(work,n) for n in ('sw.ply','sw.json','swr.json'))
failed=0
KNOWN_FILE=os.path.join(os.path.dirname(os.path.abspath(__file__)), 'sweep_known.txt')
known={l.strip() for l in open(KNOWN_FILE) if l.strip() and not l.startswith('#')} if os.path.exists(KNOWN_FILE) else set()
random.seed(int(sys.argv[1]) if len(sys.argv)>1 else 1)
big='--big' in sys.argv
sys.argv=[a for a in sys.argv if a!='--big']
for case in range(int(sys.argv[2]) if len(sys.argv)>2 else 6):
    side=random.choice(['port','starboard'])
    h=random.uniform(18,28); w=random.uniform(14,26)
    nw=random.randint(3,7); sp=random.uniform(3.5,5.5)
    hh=random.uniform(2.5,5.0); hw=hh*random.uniform(0.6,1.6)
    ns=random.randint(2,5)
    top=h-random.uniform(2.0,3.5); low=hh+random.uniform(1.5,4)
    gaps=[random.uniform(2.5,6) for _ in range(ns-1)]
    while gaps and top-sum(gaps) < low: gaps.pop()
    zs=[top]
    for g in gaps: zs.append(zs[-1]-g)
    noise=random.choice([0.01,0.02,0.03,0.05]); outl=random.choice([0.0,0.02,0.05])
    pts=random.choice([400000,1000000,2000000,3000000]+([10000000,30000000] if big else []))
    walls=random.choice(['sides','sides','outer','inner','all','bulkheads'])
    sw=random.uniform(1.0,3.5); ring=random.uniform(1.5,3.0); face=random.uniform(0.15,0.5)
    stiff_d=random.uniform(0.15,0.5); stiff_s=random.uniform(0.6,1.1)
    extra=['--stringer-walls',walls,'--stringer-width',f'{sw:.2f}','--ring-depth',f'{ring:.2f}','--face-plate',f'{face:.2f}',
           '--stiffener-depth',f'{stiff_d:.2f}','--stiffener-spacing',f'{stiff_s:.2f}']
    if walls=='sides' and random.random()<0.5 and len(zs)>=2:
        # the inner side's decks half-way between the outer side's
        inner=[(a+b)/2 for a,b in zip(zs,zs[1:])]
        extra+=['--inner-stringers',','.join(f'{z:.2f}' for z in inner)]
    if random.random()<0.5:
        extra+=['--unscanned',f'bottom:{random.uniform(-5,5):.1f},0,0,{random.uniform(1,3):.1f}']
    drift=random.choice(['0,0','0.1,0.2','0.25,0.5']); cov=random.choice([1.0,1.0,0.1,0.05]); wav=random.choice([0,0.02])
    args=[T,'generate','--side',side,'--points',str(pts),'--seed',str(case+7),'--webframes',str(nw),'--webframe-spacing',f'{sp:.3f}',
          '--stringers',','.join(f'{z:.2f}' for z in zs),'--noise',str(noise),'--outliers',str(outl),'--width',f'{w:.2f}','--height',f'{h:.2f}',
          '--hopper-height',f'{hh:.2f}','--hopper-width',f'{hw:.2f}','--drift',drift,'--top-stringer-coverage',str(cov),'--waviness',str(wav)]+extra+['--out',SCAN,'--truth',TRUTH]
    g=subprocess.run(args,capture_output=True,text=True)
    if g.returncode: print('GEN FAIL', g.stderr.strip()[:200]); failed+=1; continue
    r=subprocess.run([T,'segment',SCAN,'--side',side,'--report',REPORT],capture_output=True,text=True)
    if r.returncode: print('SEG FAIL', r.stderr.strip()[:300]); failed+=1; continue
    t=json.load(open(TRUTH)); rep=json.load(open(REPORT))
    import math
    bad_hull=[]
    for key,tp in t['hull']:
        fp=rep['hull'].get(key)
        if not fp: bad_hull.append(key+':missing'); continue
        fp=fp['plane']; c=sum(a*b for a,b in zip(tp[:3],fp[:3]))
        ang=math.degrees(math.acos(max(-1,min(1,c))))
        if ang>2: bad_hull.append(f'{key}:{ang:.1f}deg')
    hull=7-len(bad_hull)
    ws=rep['webframe_spacings']; ss=rep['stringer_spacings']
    we = max([abs(a-b) for a,b in zip(ws,t['webframe_spacings'])] or [0]) if len(ws)==len(t['webframe_spacings']) else None
    se = max([abs(a-b) for a,b in zip(ss,t['stringer_spacings'])] or [0]) if len(ss)==len(t['stringer_spacings']) else None
    ok = hull==7 and we is not None and se is not None and we<=(0.02 if drift!='0,0' else 0.01) and se<=0.05
    # Extra decks only, each doubted (confidence below 0.5), the confident ones where the truth
    # has them: the report said so, nothing misleads.
    doubted_extra=False
    confident=[d for d in rep['stringer_decks'] if d['confidence']['value']>=0.5]
    if not ok and hull==7 and we is not None and we<=(0.02 if drift!='0,0' else 0.01) and len(confident)==len(t['stringer_z']) and len(rep['stringer_decks'])>len(confident):
        cz=sorted((d['z'] for d in confident), reverse=True)
        gaps=[a-b for a,b in zip(cz,cz[1:])]
        doubted_extra = all(abs(a-b)<=0.05 for a,b in zip(gaps,t['stringer_spacings']))
    key=' '.join(args[1:-4])
    if ok: verdict='OK  ' if key not in known else 'FIXED (remove it from tests/sweep_known.txt) '
    elif doubted_extra: verdict='DOUBTED '
    elif key in known: verdict='KNOWN '
    else:
        verdict='BAD '
        open('/tmp/bad_cases.txt','a').write(key+'\n'); failed+=1
    print(verdict+f"{side} {pts} pts walls={walls} sw={sw:.1f} ring={ring:.1f} face={face:.2f} stiff={stiff_d:.2f}@{stiff_s:.2f} h={h:.1f} w={w:.1f} hop={hh:.1f}x{hw:.1f} wf={nw}@{sp:.2f} st={['%.1f'%z for z in zs]} noise={noise} outl={outl} drift={drift} cov={cov} wav={wav} | hull {hull}/7 wf {len(rep['webframes'])}/{len(t['webframe_x'])} err {we} st {len(rep['stringer_decks'])}/{len(t['stringer_z'])} err {se}" + ('' if ok else ' bad hull '+str(bad_hull)+' warnings: '+'; '.join(rep['warnings'])[:300]))
for f in (SCAN,TRUTH,REPORT):
    if os.path.exists(f): os.remove(f)
os.rmdir(work)
print(f'sweep: {failed} case(s) failed')
sys.exit(1 if failed else 0)
