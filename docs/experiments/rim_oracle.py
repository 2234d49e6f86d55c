"""The edge model of src/detect/profile.rs (its radial part: outside 1, u; inside R, R x, T, T x, on
luminance, no along-rim terms), replicated in numpy and fitted to one sector's pixels of a rendered drop,
and to "oracle" pixels made from the exact radiance along the sector's central normal (no along-rim
variation), averaged over each pixel's continuous footprint or over the renderer's n x n samples.

    SMOOTH=32 YAW=2.0 RADIUS=100 THETA=95.6 cargo test --release --test suite refine::rim_profile -- --ignored --nocapture \
        | grep '^exact\|^pixel' > /tmp/rp.txt
    python3 docs/experiments/rim_oracle.py /tmp/rp.txt 95.6 100

Session 10 (issue 10): that sector, real pixels e -0.24 px, oracle pixels +0.00 (8 x 8 samples +0.01);
the full city (no SMOOTH) at 73.1 deg: real -0.21, oracle -0.28.
"""
import numpy as np, sys
fn, theta, r = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
n_ior=1.333
ex=[];px=[]
for l in open(fn):
    a=l.split()
    if a[0]=='exact': ex.append((float(a[2]),float(a[3])))
    else: px.append((float(a[2]),float(a[3])))
ex=np.array(ex); px=np.array(px)
B=ex[ex[:,0]>=0,1][0]
def Dex(u):
    return np.interp(u, ex[:,0], ex[:,1], left=np.nan, right=ex[-1,1])
th=np.radians(theta); wx,wy=abs(np.cos(th)),abs(np.sin(th))
g=(np.arange(24)+0.5)/24-0.5
OX,OY=np.meshgrid(g,g); off=(OX*wx+OY*wy).ravel()  # t offsets over the pixel (signs irrelevant by symmetry)
def fres(s):
    ci=np.sqrt(np.clip(1-s*s,0,1)); ct=np.sqrt(1-s*s/n_ior**2)
    rs=((ci-n_ior*ct)/(ci+n_ior*ct))**2; rp=((ct-n_ior*ci)/(ct+n_ior*ci))**2
    return 0.5*(rs+rp), 0.5*((1-rs)**2+(1-rp)**2), ci
def funcs(u, variant):
    out=u>=0
    s=np.clip(1+np.minimum(u,0)/r,0,1)
    R,T,x=fres(s)
    if variant=='sum': T=1-R  # all internal paths: sum R^N (1-R)^2 = 1-R
    F=[np.where(out,1.0,R), np.where(out,u,0.0), np.where(out,0,R*x), np.where(out,0,T), np.where(out,0,T*x)]
    return np.array(F)
def basis(t,e,variant):
    u=t[:,None]+off[None,:]-e
    F=funcs(u.ravel(),variant).reshape(5,len(t),-1)
    return F.mean(axis=2).T
sel=(px[:,0]>-1.5)&(px[:,0]<2.5)
t=px[sel,0]; v=px[sel,1]
# oracle pixels from the 1D exact profile
u=t[:,None]+off[None,:]
orc=np.nanmean(Dex(u),axis=1)
print("pixels",len(t),"oracle-vs-real rms %.4f max %.4f"%(np.sqrt(np.mean((orc-v)**2)),np.max(abs(orc-v))))
for variant in ['model','sum']:
  for name,data in [('real',v),('oracle',orc)]:
    best=None
    for e in np.arange(-0.6,0.6001,0.01):
        A=basis(t,e,variant); c,res,_,_=np.linalg.lstsq(A,data,rcond=None)
        s=np.sum((A@c-data)**2)
        if best is None or s<best[1]: best=(e,s)
    print(variant,name,"best e %+.3f rms %.4f"%(best[0],np.sqrt(best[1]/len(t))))
# the renderer's 8 x 8 samples instead of the continuous footprint
for ns in [8, 16, 64]:
    g8=(np.arange(ns)+0.5)/ns-0.5
    X8,Y8=np.meshgrid(g8,g8); off8=(X8*np.cos(th)+Y8*np.sin(th)).ravel()
    orc8=np.nanmean(Dex(t[:,None]+off8[None,:]),axis=1)
    best=None
    for e in np.arange(-0.6,0.6001,0.01):
        A=basis(t,e,'model'); c,_,_,_=np.linalg.lstsq(A,orc8,rcond=None); s=np.sum((A@c-orc8)**2)
        if best is None or s<best[1]: best=(e,s)
    print("oracle with %dx%d samples: best e %+.3f rms %.4f, vs real rms %.4f"%(ns,ns,best[0],np.sqrt(best[1]/len(t)),np.sqrt(np.mean((orc8-v)**2))))
