# The web viewer's pages (docs/web.md): copied to <build>/share/motiondb/web, where motiondbd
# (<build>/bin) finds them as ../share/motiondb/web, and installed to the same place under the
# prefix. three.js is Debian's libjs-three, served from /usr/share/javascript/three.
file(GLOB_RECURSE WEB_FILES CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
  ${CMAKE_CURRENT_SOURCE_DIR}/*.html ${CMAKE_CURRENT_SOURCE_DIR}/*.css
  ${CMAKE_CURRENT_SOURCE_DIR}/*.js)
set(WEB_OUT_DIR ${PROJECT_BINARY_DIR}/share/motiondb/web)
set(WEB_OUTPUTS)
foreach(f ${WEB_FILES})
  add_custom_command(OUTPUT ${WEB_OUT_DIR}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${WEB_OUT_DIR}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  list(APPEND WEB_OUTPUTS ${WEB_OUT_DIR}/${f})
endforeach()
add_custom_target(motiondb_web ALL DEPENDS ${WEB_OUTPUTS})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION share/motiondb/web
  FILES_MATCHING PATTERN "*.html" PATTERN "*.css" PATTERN "*.js")
