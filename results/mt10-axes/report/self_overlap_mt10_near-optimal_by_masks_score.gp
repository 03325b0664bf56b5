set terminal pngcairo noenhanced size 900,600 font 'Sans,10'
set output "/work/main/results/mt10-axes/report/self_overlap_mt10_near-optimal_by_masks_score.png"
set title "Jaccard overlap of each mask with its own initialisation, mt10 / near-optimal, by masks.score"
set xlabel "step"
set ylabel "Jaccard"
set key below center horizontal Left reverse samplen 2 width 1
set lmargin at screen 0.09
set rmargin at screen 0.97
set grid
plot "/work/main/results/mt10-axes/report/self_overlap_mt10_near-optimal_by_masks_score.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#E69F00" notitle, "/work/main/results/mt10-axes/report/self_overlap_mt10_near-optimal_by_masks_score.dat" index 0 using 1:2 with lines lw 2 lc rgb "#E69F00" title "harmodt-f [score=paper]", "/work/main/results/mt10-axes/report/self_overlap_mt10_near-optimal_by_masks_score.dat" index 1 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#56B4E9" notitle, "/work/main/results/mt10-axes/report/self_overlap_mt10_near-optimal_by_masks_score.dat" index 1 using 1:2 with lines lw 2 lc rgb "#56B4E9" title "harmodt-f [score=normalized, scope=block_weights]", "/work/main/results/mt10-axes/report/self_overlap_mt10_near-optimal_by_masks_score.dat" index 2 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#009E73" notitle, "/work/main/results/mt10-axes/report/self_overlap_mt10_near-optimal_by_masks_score.dat" index 2 using 1:2 with lines lw 2 lc rgb "#009E73" title "harmodt-f [score=normalized]", "/work/main/results/mt10-axes/report/self_overlap_mt10_near-optimal_by_masks_score.dat" index 3 using 1:4:5 with filledcurves fs transparent solid 0.12 noborder lc rgb "#0072B2" notitle, "/work/main/results/mt10-axes/report/self_overlap_mt10_near-optimal_by_masks_score.dat" index 3 using 1:2 with lines lw 2 lc rgb "#0072B2" title "harmodt-s [score=normalized]"
