// The page cvg-view serves (web/: HTML, CSS, JavaScript, no build step and nothing fetched from
// elsewhere), compiled into the tool by embed_web.cmake so that it works offline and no request
// path reaches the file system.
#pragma once

#include <string_view>
#include <vector>

namespace pbvo::tools {

/// @brief One file of the page: its route ("/", "/viewer.js", ...), bytes and MIME type.
struct WebAsset {
  const char* route;
  std::string_view content;
  const char* mimeType;
};

/// @brief Every file of the page (web_assets.cpp, generated at build time from web/).
const std::vector<WebAsset>& webAssets();

}  // namespace pbvo::tools
