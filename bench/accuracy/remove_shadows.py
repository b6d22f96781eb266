#!/usr/bin/env python3
"""remove_shadows.py SRC DST: a copy of the simulated dataset SRC in which every BSE segment
image is b + ψ̄ (its ground-truth shadow added back, 8- or 16-bit PNG), i.e. the same
acquisition without shadows: the bound on what shadow handling can reach (bench/README.md
"Accuracy"). Pure Python (zlib); run with /usr/bin/python3."""
import sys, os, shutil, zlib, struct, zipfile, ast, array
src, dst = sys.argv[1], sys.argv[2]
if os.path.exists(dst): shutil.rmtree(dst)
shutil.copytree(src, dst)
def read_png(path):
    d = open(path,'rb').read(); assert d[:8]==b'\x89PNG\r\n\x1a\n'
    i=8; idat=b''
    while i < len(d):
        n,=struct.unpack('>I',d[i:i+4]); t=d[i+4:i+8]; c=d[i+8:i+8+n]; i+=12+n
        if t==b'IHDR': w,h,bd,ct=struct.unpack('>IIBB',c[:10])
        elif t==b'IDAT': idat+=c
    assert ct==0, ct
    bpp = 1 if bd==8 else 2
    raw=zlib.decompress(idat); stride=w*bpp; out=bytearray(); prev=bytearray(stride)
    p=0
    for y in range(h):
        f=raw[p]; line=bytearray(raw[p+1:p+1+stride]); p+=1+stride
        for x in range(stride):
            a=line[x-bpp] if x>=bpp else 0; b=prev[x]; c=prev[x-bpp] if x>=bpp else 0
            if f==1: line[x]=(line[x]+a)&255
            elif f==2: line[x]=(line[x]+b)&255
            elif f==3: line[x]=(line[x]+(a+b)//2)&255
            elif f==4:
                pa=abs(b-c); pb=abs(a-c); pc=abs(a+b-2*c)
                pr=a if pa<=pb and pa<=pc else (b if pb<=pc else c)
                line[x]=(line[x]+pr)&255
        out+=line; prev=line
    if bd==8: vals=list(out); mx=255
    else: vals=[out[2*k]<<8|out[2*k+1] for k in range(w*h)]; mx=65535
    return w,h,bd,vals,mx
def write_png(path,w,h,bd,vals):
    raw=bytearray()
    for y in range(h):
        raw.append(0)
        row=vals[y*w:(y+1)*w]
        if bd==8: raw+=bytes(row)
        else:
            for v in row: raw+=bytes((v>>8,v&255))
    def chunk(t,c): return struct.pack('>I',len(c))+t+c+struct.pack('>I',zlib.crc32(t+c)&0xffffffff)
    png=b'\x89PNG\r\n\x1a\n'+chunk(b'IHDR',struct.pack('>IIBBBBB',w,h,bd,0,0,0,0))+chunk(b'IDAT',zlib.compress(bytes(raw),6))+chunk(b'IEND',b'')
    open(path,'wb').write(png)
def load(path,key):
    b=zipfile.ZipFile(path).read(key+'.npy'); hl=struct.unpack('<H',b[8:10])[0]; hd=ast.literal_eval(b[10:10+hl].decode())
    a=array.array('f'); a.frombytes(b[10+hl:]); return a,hd['shape']
segs=[s for s in os.listdir(src) if os.path.isdir(os.path.join(src,s)) and s not in ('SE','camera','truth')]
segs.sort()
for f in sorted(os.listdir(os.path.join(src,'truth'))):
    if not f.endswith('.npz'): continue
    v=f[:-4]; psi,shape=load(os.path.join(src,'truth',f),'shadow_map')
    K,H,W=shape
    for k,s in enumerate(segs):
        w,h,bd,vals,mx=read_png(os.path.join(src,s,v+'.png')); assert (w,h)==(W,H)
        off=k*H*W
        vals=[min(mx,max(0,round(vals[i]+psi[off+i]*mx))) for i in range(W*H)]
        write_png(os.path.join(dst,s,v+'.png'),w,h,bd,vals)
print('segments',segs)
