import sys, numpy as np, yaml
from drake_gait.run import simulate
from drake_gait.scenario import load_scenario
from drake_gait.report import compute_metrics
sc=sys.argv[1]; dur=float(sys.argv[2]); sets=sys.argv[3:]
ov={"meshcat.record": False, "controller": {"_tag": "!Stack"}, "duration": dur}
for it in sets:
    k,v=it.split("=",1); ov[k]=yaml.safe_load(v)
run=simulate(load_scenario(sc, ov))
m=compute_metrics(run)
print("fell", m["fell"], m.get("fall_time"), "joints", round(m["joint_rms_error_rad"]["overall"],3), "agree", {k:round(v,2) for k,v in m["contact_agreement"]["per_foot"].items()})
x=run.column("x"); print("speed", (x[-1]-x[0])/(run.t[-1]-run.t[0]))
for i in range(4):
    st=run.stance[:,i]>0.5; c=run.contact[:,i]>0.5
    # phase within each stance interval
    idx=np.flatnonzero(np.diff(np.r_[0,st.astype(int),0]))
    starts,ends=idx[::2],idx[1::2]
    bins=np.zeros(10); cnt=np.zeros(10)
    for a,b in zip(starts,ends):
        if b-a<5: continue
        u=((np.arange(a,b)-a)/(b-a)*10).astype(int)
        np.add.at(bins,u,c[a:b]); np.add.at(cnt,u,1)
    sw=~st; print("leg",i,"stance deciles",np.round(bins/np.maximum(cnt,1),2), "swing contact", round(c[sw].mean(),3))
from drake_gait.model import QUADRUPED_JOINT_MAP
q_rt = QUADRUPED_JOINT_MAP.to_paper(run.desired_state[:, :12])
t=run.t; vx=np.gradient(x,t); pitch=run.column("pitch"); z=run.column("z")

for a in np.arange(0, t[-1]-0.49, 1.0):
    m_=(t>=a)&(t<a+1.0)
    st=np.repeat(run.stance[m_]>0.5,3,axis=1)
    e=run.q_measured[m_]-q_rt[m_]
    print(f"[{a:4.1f}] vx {vx[m_].mean():5.2f} pitch {pitch[m_].mean():6.3f}±{pitch[m_].std():.3f} z {z[m_].mean():.3f} trk stance {np.sqrt(np.mean(e[st]**2)):.3f} swing {np.sqrt(np.mean(e[~st]**2)):.3f} gen {np.sqrt(np.mean((run.q_measured[m_]-run.q_desired[m_])**2)):.3f}")
