# One subdirectory per adapter; each keeps its vendor library PRIVATE.
add_subdirectory(files)
add_subdirectory(synthetic)
add_subdirectory(mujoco)
add_subdirectory(sqlite)
add_subdirectory(report)
add_subdirectory(dds)
add_subdirectory(vision)
