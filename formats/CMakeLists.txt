# SPDX-License-Identifier: MIT
# One library per format over a small common vocabulary, and a thin dispatcher over those built:
#   common     mocap::format_common  FileFormat, Load/SaveOptions, SourceInfo (motion_file.h)
#   bvh        mocap::bvh            BVH document, reader, writer, canonical mapping
#   acclaim    mocap::acclaim        ASF/AMC (Acclaim) documents, readers, writers
#   gltf       mocap::gltf           glTF 2.0 / GLB through tinygltf
#   fbx        mocap::fbx            binary and ASCII FBX writer of our own (zlib)
#   assimp     mocap::assimp         FBX, Collada and the rest through Assimp (MOCAP_WITH_ASSIMP)
#   mesh       mocap::mesh           OBJ meshes and vertex caches: PC2, MDD, OBJ sequences,
#                                    OpenEXR vertex-animation textures (MOCAP_WITH_OPENEXR)
#   makehuman  mocap::makehuman      MakeHuman exports (.mhskel, .mhw, .obj, .target)
#   any        mocap::formats        LoadMotion / SaveMotion, dispatched on the extension
add_subdirectory(common)
add_subdirectory(bvh)
add_subdirectory(acclaim)
add_subdirectory(gltf)
add_subdirectory(fbx)
if(MOCAP_WITH_ASSIMP)
  add_subdirectory(assimp)
endif()
add_subdirectory(mesh)
add_subdirectory(makehuman)
add_subdirectory(any)
