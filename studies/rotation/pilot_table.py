#!/usr/bin/env python3
"""Table of the rotation pilot of docs/reproduction.md (issue 15): per member of the given sweep directories, the
model (rotation or translation), K_ad, mu_r, seed, the final mean coordination, the deposit's C = N V_p/(W^2 top)
(top = 99th percentile of z + r), porosity 1 - C, the mean particle height change between the snapshots at 0.3 s and
the end, and the final kinetic energy (a sweep whose members swept rolling_friction is a rotating one).
usage: pilot_table.py SWEEP_DIR...  (stdlib; W = 0.7 mm, r = 50 um)
"""
import csv, glob, math, os, re, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "paper"))
import summarize as S
W=7e-4; r=5e-5; Vp=4/3*math.pi*r**3
def member_rows(sweep, label):
    out=[]
    for d in sorted(x for x in glob.glob(sweep+'/*/seed_[0-9]*') if os.path.isdir(x)):
        name=os.path.basename(os.path.dirname(d))
        k=re.search(r'material\.adhesion=([0-9.]+)', name).group(1)
        mu=re.search(r'rolling_friction=([0-9.]+)', name)
        mu = mu.group(1) if mu else '-'
        if not os.path.exists(d+'/summary.json'): out.append((label,k,mu,os.path.basename(d),'running')); continue
        rows=list(S.bare_rows(csv.DictReader(open(d+'/particles_final.csv'))))
        z=[float(q['z'])+r for q in rows]
        top=S.percentile(z,0.99)
        C=len(rows)*Vp/(W*W*top)
        ts=list(S.bare_rows(csv.DictReader(open(d+'/timeseries.csv'))))
        coord=float(ts[-1]['mean_coordination'])
        def at(t):
            return min(ts,key=lambda q:abs(float(q['time'])-t))
        h0=float(at(0.3)['paper_layer_height']); h1=float(ts[-1]['paper_layer_height'])
        # mean particle height change from the snapshots
        try:
            m0,m1=S.snapshot_heights(d,0.3); dz=100*(m1-m0)/m0
        except Exception as e:
            dz=float('nan')
        ke=float(ts[-1]['kinetic_energy'])
        out.append((label,k,mu,os.path.basename(d),f'{coord:.3f}',f'{C:.3f}',f'{1-C:.3f}',f'{dz:+.3f} %',f'{ke:.2e}',len(rows)))
    return out
rows=[]
for sweep in sys.argv[1:]:
    names=' '.join(os.listdir(sweep))
    rows+=member_rows(sweep, 'rotation' if 'rolling_friction' in names else 'translation')
print('| model | K_ad [N/m] | mu_r | seed | mean coordination | deposit C | porosity 1 - C | mean height change 0.3 -> 0.4 s | kinetic energy at 0.4 s [J] | N |')
print('|---|---|---|---|---|---|---|---|---|---|')
for r_ in rows: print('| '+' | '.join(str(x) for x in r_)+' |')
