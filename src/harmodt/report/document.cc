// The report's document model (see document.h): Markdown and HTML from one list of blocks.
#include "harmodt/report/document.h"

#include <cctype>
#include <fstream>
#include <utility>

namespace harmodt::report {
namespace {

// `s` as HTML text: <, > and & escaped, **bold** spans as <b>...</b>.
std::string Html(const std::string& s) {
  std::string o;
  bool bold = false;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s.compare(i, 2, "**") == 0) {
      o += bold ? "</b>" : "<b>";
      bold = !bold, ++i;
    } else if (s[i] == '<')
      o += "&lt;";
    else if (s[i] == '>')
      o += "&gt;";
    else if (s[i] == '&')
      o += "&amp;";
    else
      o += s[i];
  }
  return o;
}

}  // namespace

void Document::Heading(const std::string& text) { blocks_.push_back({Block::kHeading, text, {}, ""}); }

void Document::Para(const std::string& text) { blocks_.push_back({Block::kPara, text, {}, ""}); }

void Document::Table(std::vector<std::vector<std::string>> rows) {
  blocks_.push_back({Block::kTable, "", std::move(rows), ""});
}

void Document::Figure(const std::string& caption, const std::string& src) {
  blocks_.push_back({Block::kImage, caption, {}, src});
}

void Document::ReplaceCells(size_t first, const std::map<std::string, std::string>& cells) {
  for (size_t b = first; b < blocks_.size(); ++b)
    for (auto& row : blocks_[b].rows)
      for (auto& c : row)
        if (auto it = cells.find(c); it != cells.end()) c = it->second;
}

void Document::WriteMarkdown(const std::string& path) const {
  std::ofstream o(path);
  for (const Block& b : blocks_) {
    if (b.kind == Block::kHeading) o << (&b == &blocks_[0] ? "# " : "## ") << b.text << "\n\n";
    if (b.kind == Block::kPara) o << b.text << "\n\n";
    if (b.kind == Block::kImage) o << "![" << b.text << "](" << b.src << ")\n\n*" << b.text << "*\n\n";
    if (b.kind != Block::kTable) continue;
    for (size_t i = 0; i < b.rows.size(); ++i) {
      o << "|";
      for (const auto& c : b.rows[i]) o << " " << c << " |";
      o << "\n";
      if (i == 0) {
        o << "|";
        for (size_t k = 0; k < b.rows[0].size(); ++k) o << "---|";
        o << "\n";
      }
    }
    o << "\n";
  }
}

void Document::WriteHtml(const std::string& path, const std::string& title) const {
  std::ofstream o(path);
  o << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" << Html(title)
    << "</"
       "title><style>body{font-family:sans-serif;max-width:1000px;margin:auto}table{border-collapse:"
       "collapse}"
       "td,th{border:1px solid #999;padding:3px 8px}img{max-width:100%}</style></head><body>\n";
  for (const Block& b : blocks_) {
    if (b.kind == Block::kHeading)
      o << (&b == &blocks_[0] ? "<h1>" : "<h2>") << Html(b.text)
        << (&b == &blocks_[0] ? "</h1>\n" : "</h2>\n");
    if (b.kind == Block::kPara) o << "<p>" << Html(b.text) << "</p>\n";
    if (b.kind == Block::kImage)
      o << "<figure><img src=\"" << b.src << "\" alt=\"" << Html(b.text) << "\"><figcaption>" << Html(b.text)
        << "</figcaption></figure>\n";
    if (b.kind != Block::kTable) continue;
    o << "<table>\n";
    for (size_t i = 0; i < b.rows.size(); ++i) {
      o << "<tr>";
      for (const auto& c : b.rows[i]) o << (i ? "<td>" : "<th>") << Html(c) << (i ? "</td>" : "</th>");
      o << "</tr>\n";
    }
    o << "</table>\n";
  }
  o << "</body></html>\n";
}

std::string FileSafe(const std::string& s) {
  std::string o;
  for (char c : s) {
    const bool keep = std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
    if (keep || (!o.empty() && o.back() != '_')) o += keep ? c : '_';
  }
  while (!o.empty() && o.back() == '_') o.pop_back();
  return o;
}

}  // namespace harmodt::report
