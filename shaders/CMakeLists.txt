# walkscan::shaders — every shaders/*.comp compiled at build time by glslangValidator (Vulkan 1.2 SPIR-V) into the
# build directory and embedded into the binary as uint32 arrays, looked up by name through shaders/embedded.h.
# The GLSL headers in shared/ compile as C++ too; C++ code includes them as "shaders/shared/<name>.h".
#
# The kernel list is the folder's *.comp files (globbed with CONFIGURE_DEPENDS, so adding a kernel is dropping a file
# in): each one is compiled with a depfile, so editing a shared header recompiles exactly its users.
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

file(GLOB WALKSCAN_SHADER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.comp)
list(SORT WALKSCAN_SHADER_SOURCES)

set(gen_dir ${CMAKE_BINARY_DIR}/generated/shaders)
file(MAKE_DIRECTORY ${gen_dir})
set(spv_headers "")
set(includes "")
set(entries "")
foreach(src IN LISTS WALKSCAN_SHADER_SOURCES)
    get_filename_component(name ${src} NAME_WE)
    set(out ${gen_dir}/${name}.spv.h)
    add_custom_command(
        OUTPUT ${out}
        COMMAND ${GLSLANG_VALIDATOR} --quiet --target-env vulkan1.2 -I${CMAKE_SOURCE_DIR}
                --vn ws_spv_${name} --depfile ${gen_dir}/${name}.d -o ${out} ${src}
        DEPENDS ${src}
        DEPFILE ${gen_dir}/${name}.d
        COMMENT "glslangValidator ${name}.comp"
        VERBATIM)
    list(APPEND spv_headers ${out})
    string(APPEND includes "#include \"${name}.spv.h\"\n")
    string(APPEND entries "    {\"${name}\", ws_spv_${name}, sizeof(ws_spv_${name}) / sizeof(std::uint32_t)},\n")
endforeach()

configure_file(embedded.cpp.in ${gen_dir}/embedded.cpp @ONLY)

add_library(walkscan_shaders STATIC ${gen_dir}/embedded.cpp ${spv_headers})
add_library(walkscan::shaders ALIAS walkscan_shaders)
target_include_directories(walkscan_shaders PUBLIC ${CMAKE_SOURCE_DIR} PRIVATE ${gen_dir})
target_link_libraries(walkscan_shaders PRIVATE walkscan::warnings)
