set terminal pngcairo noenhanced size 900,600 font 'Sans,10'
set output "/work/main/results/mt10-axes/report-defaults/overlap_harmodt-r_masks_sparsity_0_2_s1.png"
set title "mask overlap harmodt-r/masks.sparsity=0.2/s1"
set xtics ("reach" 0, "push" 1, "pick-place" 2, "door-open" 3, "drawer-open" 4, "drawer-close" 5, "button-press-topdown" 6, "peg-insert-side" 7, "window-open" 8, "window-close" 9) rotate by 60 right
set ytics ("reach" 0, "push" 1, "pick-place" 2, "door-open" 3, "drawer-open" 4, "drawer-close" 5, "button-press-topdown" 6, "peg-insert-side" 7, "window-open" 8, "window-close" 9)
set xrange [-0.5:9.5]
set yrange [-0.5:9.5] reverse
set palette rgb 33,13,10
set cblabel "Jaccard overlap"
set view map
plot "/work/main/results/mt10-axes/report-defaults/overlap_harmodt-r_masks_sparsity_0_2_s1.dat" using 1:2:3 with image notitle, '' using 1:2:(sprintf('%.2f', $3)) with labels notitle
