# hrad_storage: the out-of-core page store (LMDB + zstd). See doc/storage.md.
hrad_module(hrad_storage hrad_util PkgConfig::LMDB PkgConfig::ZSTD)
# Code includes these headers as "storage/page_store.h".
target_include_directories(hrad_storage PUBLIC ${PROJECT_SOURCE_DIR})
