# Writes the README picture's scene: four UV spheres (iridescent metal, brushed
# metal, a red base under a clearcoat with its own striped normal map, and a
# thin film over dark plastic), no lights, so vkwave lights it with the studio:
#   python3 .ci/images/extension_spheres.py spheres.gltf
#   vkwave render spheres.gltf --width 640 --height 320 --spp 64 -o .ci/images/studio.png
import json, math, struct, base64, zlib
# UV sphere with normals, uvs, tangents
def sphere(nu=64, nv=32):
    P=[];N=[];U=[];T=[];I=[]
    for j in range(nv+1):
        v=j/nv; th=v*math.pi
        for i in range(nu+1):
            u=i/nu; ph=u*2*math.pi
            x=math.sin(th)*math.cos(ph); y=math.cos(th); z=math.sin(th)*math.sin(ph)
            P+= [x,y,z]; N+=[x,y,z]; U+=[u*4,v*2]
            T+=[-math.sin(ph),0,math.cos(ph),1]
    for j in range(nv):
        for i in range(nu):
            a=j*(nu+1)+i; b=a+nu+1
            I+=[a,a+1,b,a+1,b+1,b]
    return P,N,U,T,I
P,N,U,T,I=sphere()
bin=b''
views=[];acc=[]
def add(data,fmt,comp,typ,count,extra={}):
    global bin
    while len(bin)%4: bin+=b'\0'
    raw=struct.pack('<%d%s'%(len(data),fmt),*data)
    views.append({"buffer":0,"byteOffset":len(bin),"byteLength":len(raw)})
    bin+=raw
    a={"bufferView":len(views)-1,"componentType":comp,"type":typ,"count":count}; a.update(extra)
    acc.append(a); return len(acc)-1
nv=len(P)//3
pos=add(P,'f',5126,"VEC3",nv,{"min":[-1,-1,-1],"max":[1,1,1]})
nrm=add(N,'f',5126,"VEC3",nv)
uv=add(U,'f',5126,"VEC2",nv)
tan=add(T,'f',5126,"VEC4",nv)
idx=add(I,'I',5125,"SCALAR",len(I))
# bumpy normal map PNG 16x16: stripes
def png(w,h,rows):
    raw=b''.join(b'\0'+bytes(r) for r in rows)
    def chunk(t,d): return struct.pack('>I',len(d))+t+d+struct.pack('>I',zlib.crc32(t+d)&0xffffffff)
    return b'\x89PNG\r\n\x1a\n'+chunk(b'IHDR',struct.pack('>IIBBBBB',w,h,8,6,0,0,0))+chunk(b'IDAT',zlib.compress(raw))+chunk(b'IEND',b'')
rows=[]
for y in range(16):
    r=[]
    for x in range(16):
        nx=math.sin(x/16*2*math.pi)*0.5
        n=[nx,0,math.sqrt(1-nx*nx)]
        r+= [int((c*0.5+0.5)*255) for c in n]+[255]
    rows.append(r)
img="data:image/png;base64,"+base64.b64encode(png(16,16,rows)).decode()
mats=[
 {"name":"iridescent metal","pbrMetallicRoughness":{"baseColorFactor":[0.9,0.9,0.9,1],"metallicFactor":1,"roughnessFactor":0.2},
  "extensions":{"KHR_materials_iridescence":{"iridescenceFactor":1,"iridescenceIor":1.5,"iridescenceThicknessMaximum":500}}},
 {"name":"brushed metal","pbrMetallicRoughness":{"baseColorFactor":[0.95,0.7,0.4,1],"metallicFactor":1,"roughnessFactor":0.25},
  "extensions":{"KHR_materials_anisotropy":{"anisotropyStrength":0.9}}},
 {"name":"coated red, bumpy coat","pbrMetallicRoughness":{"baseColorFactor":[0.7,0.05,0.05,1],"metallicFactor":0,"roughnessFactor":0.6},
  "extensions":{"KHR_materials_clearcoat":{"clearcoatFactor":1,"clearcoatRoughnessFactor":0.05,"clearcoatNormalTexture":{"index":0}}}},
 {"name":"soap-bubble plastic","pbrMetallicRoughness":{"baseColorFactor":[0.05,0.05,0.08,1],"metallicFactor":0,"roughnessFactor":0.1},
  "extensions":{"KHR_materials_iridescence":{"iridescenceFactor":1,"iridescenceIor":1.33,"iridescenceThicknessMaximum":400}}},
]
nodes=[];meshes=[]
for k,m in enumerate(mats):
    meshes.append({"primitives":[{"attributes":{"POSITION":pos,"NORMAL":nrm,"TEXCOORD_0":uv,"TANGENT":tan},"indices":idx,"material":k}]})
    nodes.append({"mesh":k,"translation":[(k-1.5)*2.3,0,0]})
nodes.append({"camera":0,"translation":[0,0.8,8.5],"rotation":[-0.0464,0,0,0.9989]})
d={"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":list(range(len(nodes)))}],"nodes":nodes,"meshes":meshes,
 "materials":mats,"textures":[{"source":0}],"images":[{"uri":img}],
 "cameras":[{"type":"perspective","perspective":{"yfov":0.55,"aspectRatio":2.0,"znear":0.1}}],
 "accessors":acc,"bufferViews":views,"buffers":[{"byteLength":len(bin),"uri":"data:application/octet-stream;base64,"+base64.b64encode(bin).decode()}],
 "extensionsUsed":["KHR_materials_iridescence","KHR_materials_anisotropy","KHR_materials_clearcoat"]}
import sys
json.dump(d,open(sys.argv[1] if len(sys.argv) > 1 else 'extension_spheres.gltf','w'))
