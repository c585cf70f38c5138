#pragma once
//! \file assets.h
//! The report viewer's files, embedded at build time (src/CMakeLists.txt):
//! the page template and style from web/, and web/src bundled by esbuild with
//! three.js. Defined in the generated report_assets.cpp.

#include <string_view>

namespace coverpath::detail {

std::string_view report_template();  //!< web/report.html, with /*@COVERPATH_…@*/ slots
std::string_view report_style();     //!< web/report.css
std::string_view report_script();    //!< the bundle: one IIFE script

}  // namespace coverpath::detail
