# Writes the synthetic seed files of fuzz/corpus/gltf/ (a textured quad with a camera,
# lights and KHR_materials_anisotropy, and variants that are each wrong in one way).
# Run: python3 fuzz/gen_gltf_corpus.py. Files named crash_* come from the fuzzer.
import json, struct, base64
pos=[0,0,0, 1,0,0, 0,1,0, 1,1,0]
nrm=[0,0,1]*4
tan=[1,0,0,1]*4
uv=[0,0,1,0,0,1,1,1]
idx=[0,1,2, 2,1,3]
b=struct.pack('<12f',*pos)+struct.pack('<12f',*nrm)+struct.pack('<16f',*tan)+struct.pack('<8f',*uv)+struct.pack('<6H',*idx)
def base_doc(uri=None):
    buf={"byteLength":len(b)}
    if uri: buf["uri"]=uri
    return {
     "asset":{"version":"2.0"},
     "scene":0,"scenes":[{"nodes":[0,1,2]}],
     "nodes":[{"mesh":0,"rotation":[0,0,0.3826834,0.9238795]},
              {"camera":0,"translation":[0.5,0.5,3]},
              {"extensions":{"KHR_lights_punctual":{"light":0}},"translation":[0,0,2]}],
     "cameras":[{"type":"perspective","perspective":{"yfov":0.8,"znear":0.1,"aspectRatio":1.0}}],
     "extensionsUsed":["KHR_lights_punctual","KHR_materials_anisotropy"],
     "extensions":{"KHR_lights_punctual":{"lights":[{"type":"point","intensity":5.0,"color":[1,0.9,0.8]}]}},
     "meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":1,"TANGENT":2,"TEXCOORD_0":3},"indices":4,"material":0}]}],
     "materials":[{"pbrMetallicRoughness":{"baseColorFactor":[0.8,0.5,0.3,1],"metallicFactor":1.0,"roughnessFactor":0.4},
                   "extensions":{"KHR_materials_anisotropy":{"anisotropyStrength":0.6,"anisotropyRotation":0.5}}}],
     "buffers":[buf],
     "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":48},
                    {"buffer":0,"byteOffset":96,"byteLength":64},{"buffer":0,"byteOffset":160,"byteLength":32},
                    {"buffer":0,"byteOffset":192,"byteLength":12}],
     "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                  {"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"},
                  {"bufferView":2,"componentType":5126,"count":4,"type":"VEC4"},
                  {"bufferView":3,"componentType":5126,"count":4,"type":"VEC2"},
                  {"bufferView":4,"componentType":5123,"count":6,"type":"SCALAR"}]}
def glb(doc, binchunk=b):
    j=json.dumps(doc,separators=(',',':')).encode()
    j+=b' '*((4-len(j)%4)%4)
    total=12+8+len(j)
    out=b''
    if binchunk is not None:
        bc=binchunk+b'\0'*((4-len(binchunk)%4)%4)
        total+=8+len(bc)
    out=struct.pack('<III',0x46546C67,2,total)+struct.pack('<II',len(j),0x4E4F534A)+j
    if binchunk is not None: out+=struct.pack('<II',len(bc),0x004E4942)+bc
    return out
OUT = __import__("os").path.join(__import__("os").path.dirname(__file__), "corpus", "gltf")
def w(name,data):
    name = __import__("os").path.join(OUT, name)
    open(name,'wb').write(data if isinstance(data,bytes) else json.dumps(data,separators=(",",":")).encode())
uri="data:application/octet-stream;base64,"+base64.b64encode(b).decode()
d=base_doc(uri); w("quad_datauri.gltf",d)
w("quad.glb",glb(base_doc()))
d=base_doc(uri); del d["meshes"][0]["primitives"][0]["attributes"]["TANGENT"]; w("no_tangent.gltf",d)
d=base_doc(uri); del d["meshes"][0]["primitives"][0]["indices"]; d["accessors"][0]["count"]=3; w("no_indices.gltf",d)
for m,n in [(5,"strip"),(6,"fan"),(1,"lines")]:
    d=base_doc(uri); d["meshes"][0]["primitives"][0]["mode"]=m; w(f"mode_{n}.gltf",d)
d=base_doc(uri); d["cameras"]=[{"type":"orthographic","orthographic":{"xmag":1,"ymag":1,"znear":0.1,"zfar":10}}]
d["extensions"]["KHR_lights_punctual"]["lights"]=[{"type":"directional","intensity":3},{"type":"spot","intensity":10,"spot":{"innerConeAngle":0.2,"outerConeAngle":0.5}}]
d["nodes"].append({"extensions":{"KHR_lights_punctual":{"light":1}},"translation":[0,1,2]}); d["scenes"][0]["nodes"].append(3)
w("ortho_lights.gltf",d)
d=base_doc(uri); del d["cameras"]; d["nodes"][1]={}; w("no_camera.gltf",d)
d=base_doc(uri); d["materials"][0]["extras"]={"burnish":{"brdf":"ward","alpha_x":0.1,"alpha_y":0.3}}; w("extras_ward.gltf",d)
d=base_doc(uri); d["nodes"][0]={"children":[3],"scale":[-1,1,1]}; d["nodes"].append({"mesh":0,"matrix":[1,0,0,0, 0,1,0,0, 0,0,1,0, 0.2,0,0,1]}); w("mirror_child.gltf",d)
bb=bytearray(b); bb[192:194]=struct.pack('<H',999)
w("bad_index.glb",glb(base_doc(),bytes(bb)))
d=base_doc(uri); d["extensionsRequired"]=["KHR_draco_mesh_compression"]; w("bad_required_ext.gltf",d)
d=base_doc("missing.bin"); w("bad_missing_buffer.gltf",d)
w("bad_no_bin.glb",glb(base_doc(),None))
d=base_doc(uri); d["nodes"][0]["children"]=[0]; w("bad_cycle.gltf",d)
d=base_doc(uri); d["nodes"]=[{"children":[1,1]},{"children":[2,2]},{"children":[3,3]},{"children":[4,4]},{"mesh":0}]; d["scenes"][0]["nodes"]=[0]; w("bad_shared_children.gltf",d)
d=base_doc(uri); d["accessors"][0]["count"]=100000; w("bad_count.gltf",d)
d=base_doc(uri); d["materials"][0]["extensions"]["KHR_materials_anisotropy"]["anisotropyStrength"]=7; w("bad_aniso.gltf",d)
d=base_doc(uri); d["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"]=[2,0,0,1]; w("bad_base_colour.gltf",d)
d=base_doc(uri); d["images"]=[{"uri":"data:image/png;base64,iVBORw0KGgo="}]; d["textures"]=[{"source":0}]
d["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]={"index":0}; w("bad_texture.gltf",d)
d=base_doc(uri); d["images"]=[{"uri":"albedo.png"}]; d["textures"]=[{"source":0}]
d["materials"][0]["normalTexture"]={"index":0}; w("external_texture.gltf",d)
w("bad_json.gltf",b'{"asset":{"version":"2.0"},"nodes":[{"mesh":')
w("empty.gltf",b'')
w("minimal.gltf",{"asset":{"version":"2.0"}})
d=base_doc(uri); d["images"]=[{"Uri":"albedo.png"}]; d["textures"]=[{"source":0}]
d["materials"][0]["normalTexture"]={"index":0}; w("bad_image_source.gltf",d)
d=base_doc(uri); d["cameras"][0]["type"]="orthographic"; w("bad_camera_type.gltf",d)
